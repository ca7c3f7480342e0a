"""Structural numerics shared by the pilecosim components; imports nothing of :mod:`cosim`.

Sections and materials (:mod:`structural.sections`), validators (:mod:`structural.checks`),
and, built on them, rods, beams, frames, time integrators, soil and contact laws.  The
components in :mod:`components` are thin port wrappers on these models.
"""
