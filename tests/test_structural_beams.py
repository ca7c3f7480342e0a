"""structural.beams: the Timoshenko element against the closed-form cantilever."""

from __future__ import annotations

import numpy as np
import pytest

from structural.beams import timoshenko_beam_matrices, timoshenko_element
from structural.mesh1d import chain_mesh
from structural.sections import STEEL, tube


@pytest.mark.parametrize("n_el", [1, 4])
@pytest.mark.parametrize("length", [0.8, 10.0])  # shear-dominated and bending-dominated
def test_cantilever_tip_deflection_bending_plus_shear_is_exact(n_el: int, length: float):
    sec = tube(1.0, 0.05)
    EI = STEEL.E * sec.Iy
    kGA = sec.kappa_z * STEEL.G * sec.A
    mesh = chain_mesh([length], length / n_el)
    ones = np.ones(n_el)
    M, K = timoshenko_beam_matrices(mesh, EI * ones, kGA * ones, STEEL.rho * sec.A * ones, STEEL.rho * sec.Iy * ones)
    P = 1e5
    free = np.arange(2, K.shape[0])  # clamp u_0, theta_0
    f = np.zeros(K.shape[0])
    f[-2] = P
    u = np.linalg.solve(K.toarray()[np.ix_(free, free)], f[free])
    exact = P * length**3 / (3 * EI) + P * length / kGA
    assert u[-2] == pytest.approx(exact, rel=1e-12)
    assert abs(K - K.T).max() <= 1e-12 * abs(K).max()
    assert M.diagonal()[::2].sum() == pytest.approx(STEEL.rho * sec.A * length, rel=1e-12)


def test_element_has_two_rigid_body_modes_and_the_euler_bernoulli_limit():
    K, _ = timoshenko_element(2.0e9, 1e30, 2.0)
    lam = np.linalg.eigvalsh(K)
    assert np.sum(np.abs(lam) < 1e-9 * lam.max()) == 2
    L, EI = 2.0, 2.0e9
    eb = EI / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                               [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]])
    np.testing.assert_allclose(K, eb, rtol=1e-12)
