"""Compatibility name: the FMU importer lives in :mod:`cosim.fmi.component`."""

from .fmi.component import FMUComponent, FMUState

__all__ = ["FMUComponent", "FMUState"]
