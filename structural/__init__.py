"""Structural numerics shared by the pilecosim components; imports nothing of :mod:`cosim`.

* records: :mod:`~structural.sections` (materials, cross-sections), :mod:`~structural.checks`
  (validators raising :class:`~structural.checks.SpecError`);
* mesh, elements, assembly: :mod:`~structural.mesh1d`, :mod:`~structural.rods`,
  :mod:`~structural.beams`;
* time integration: :mod:`~structural.integrators` (the one central-difference integrator,
  the stable step), :mod:`~structural.stepcache`;
* physics models: :mod:`~structural.soil`, :mod:`~structural.pile_model`,
  :mod:`~structural.hammer_model`.

The components in :mod:`components` are thin port wrappers on these models; the physics
and its verification are described in docs/physics.md.
"""
