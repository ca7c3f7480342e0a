"""Compatibility name: the FMU exporter lives in :mod:`cosim.fmi.export`."""

from .fmi.export import export_fmu

__all__ = ["export_fmu"]
