"""structural.rods and structural.mesh1d: the Rayleigh-Love rod against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import eigh

from structural.integrators import stable_step
from structural.mesh1d import chain_mesh, uniform_mesh
from structural.rods import RodSection, mesh_rod
from structural.sections import Material, solid_circle, tube

STEEL = Material(E=2.1e11, nu=0.29, rho=7800.0)


def test_free_free_rayleigh_love_frequencies_converge_at_second_order():
    sec = RodSection("H", 9.5, tube(1.03, 0.029), STEEL)
    A, Ip = sec.section.A, sec.section.Ip
    c = sec.wave_speed
    k = np.arange(1, 5) * math.pi / sec.length
    exact = c * k / np.sqrt(1 + STEEL.nu**2 * Ip / A * k**2)  # rod dispersion, free-free modes
    dzs = np.array([0.08, 0.04, 0.02])
    err = []
    for dz in dzs:
        rod = mesh_rod([sec], dz)
        w2 = eigh(rod.K.toarray(), rod.M.toarray(), eigvals_only=True)
        assert abs(w2[0]) < 1e-6 * w2[1]  # rigid-body mode
        err.append(np.abs(np.sqrt(w2[1:5]) / exact - 1))
    assert np.max(err[-1]) < 1e-3
    rate = np.polyfit(np.log(dzs), np.log(np.array(err)), 1)[0]
    np.testing.assert_allclose(rate, 2.0, atol=0.05)


def test_mesh_bookkeeping_and_interfaces():
    secs = [RodSection(f"R{i}", L, solid_circle(A), STEEL) for i, (A, L) in
            enumerate(zip((0.028, 0.173, 0.049), (2.0, 2.5, 2.0)))]
    rod = mesh_rod(secs, 0.3)  # spacing does not divide the lengths: per-section spacing
    assert rod.mass == pytest.approx(sum(s.mass for s in secs), rel=1e-12)
    assert rod.z[-1] == pytest.approx(6.5)
    assert list(rod.mesh.section_nodes) == [(0, 7), (7, 15), (15, 22)]
    K = rod.K.toarray()
    assert abs(rod.K - rod.K.T).max() == 0 and abs(rod.M - rod.M.T).max() == 0
    assert np.allclose(K @ np.ones(rod.n), 0.0, atol=1e-3)
    # uniform compression: element forces equal E A strain
    w = -1e-4 * rod.z  # lower nodes move up more: the rod shortens (compression +)
    assert np.allclose(rod.element_force(w)[:7], 2.1e11 * 0.028 * 1e-4)
    # about the CFL limit dz / c (Rayleigh-Love inertia raises it a little)
    c = secs[0].wave_speed
    assert rod.mesh.d.min() / c < stable_step(rod.M, rod.K) < 1.1 * rod.mesh.d.max() / c


def test_uniform_mesh_has_exact_spacing():
    m = uniform_mesh([16, 0, 110], 0.5)
    assert m.n_nodes == 127 and np.all(m.d == 0.5)
    assert m.section_nodes == ((0, 16), (16, 16), (16, 126))
    assert np.array_equal(m.element_section[[0, 15, 16, 125]], [0, 0, 2, 2])


def test_bad_spacing():
    with pytest.raises(ValueError, match="dz"):
        chain_mesh([1.0], 0.0)
    with pytest.raises(ValueError, match="length"):
        chain_mesh([1.0, -2.0], 0.1)
