"""Re-export of :mod:`structural.pile_model` under its former name (the physics lives there)."""

from structural.pile_model import HammerInertia, PileGeometry, PileModel, PileSpec, WaterSpec, sleeve_node_indices

__all__ = ["HammerInertia", "PileGeometry", "PileModel", "PileSpec", "WaterSpec", "sleeve_node_indices"]
