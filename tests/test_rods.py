"""components.rods: the Rayleigh-Love FDM rod reproduces the rod's natural frequencies."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import eigh

from components.rods import RodSection, mesh_rod, solid_circle, stable_step, tube


def test_free_free_rayleigh_love_frequencies():
    area, polar = tube(1.03, 0.029)
    sec = RodSection("H", 9.5, area, polar, 2.1e11, 7800.0, 0.29)
    mesh = mesh_rod([sec], 0.02)
    w2 = eigh(mesh.stiffness_matrix(), mesh.mass_matrix(), eigvals_only=True)
    c = sec.wave_speed
    for n in range(1, 5):
        k = n * math.pi / sec.length
        exact = c * k / math.sqrt(1 + sec.nu**2 * polar / area * k**2)  # GUIDE.md
        assert math.sqrt(w2[n]) == pytest.approx(exact, rel=1e-3)
    assert abs(w2[0]) < 1e-6 * w2[1]  # rigid-body mode


def test_mesh_bookkeeping_and_interfaces():
    secs = [RodSection(f"R{i}", L, *solid_circle(A), 2.1e11, 7800.0, 0.29) for i, (A, L) in
            enumerate(zip((0.028, 0.173, 0.049), (2.0, 2.5, 2.0)))]
    mesh = mesh_rod(secs, 0.3)  # spacing does not divide the lengths: per-section spacing
    assert mesh.mass == pytest.approx(sum(s.mass for s in secs), rel=1e-12)
    assert mesh.z[-1] == pytest.approx(6.5)
    assert [b for b in mesh.section_nodes] == [(0, 7), (7, 15), (15, 22)]
    K = mesh.stiffness_matrix()
    assert np.allclose(K @ np.ones(mesh.n), 0.0, atol=1e-3)
    # uniform compression: element forces equal E A strain
    w = -1e-4 * mesh.z  # lower nodes move up more: the rod shortens (compression +)
    assert np.allclose(mesh.element_force(w)[:7], 2.1e11 * 0.028 * 1e-4)
    # about the CFL limit dz / c (Rayleigh-Love inertia raises it a little)
    c = secs[0].wave_speed
    assert mesh.d.min() / c < stable_step(mesh.mass_matrix(), K) < 1.1 * mesh.d.max() / c


def test_bad_spacing():
    with pytest.raises(ValueError, match="dz"):
        mesh_rod([RodSection("a", 1.0, 1.0, 0.1, 1.0, 1.0, 0.0)], 0.0)
