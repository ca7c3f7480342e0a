"""Shell interaction stiffness (structural.shell): closed-form limits of the corrected shell equations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from structural.shell import Shell, load_coefficients, modal_matrix, natural_frequencies, radial_stiffness, ring_stiffness

IN = 0.0254
PILE = dict(R=18 * IN, h=1 * IN)


def ring_frequency(sh: Shell, n: int) -> float:
    """Inextensional ring mode n (plane strain plate modulus): w^2 = D_b n^2 (n^2-1)^2 / (rho h R^4 (n^2+1))."""
    return math.sqrt(sh.D_b * n**2 * (n**2 - 1) ** 2 / (sh.rho * sh.h * sh.R**4 * (n**2 + 1)))


@pytest.mark.parametrize("n", [2, 3, 4, 6])
def test_long_shell_lowest_frequency_is_the_ring_mode(n: int) -> None:
    sh = Shell(L=2000.0, **PILE)
    assert natural_frequencies(sh, 1, n)[0] == pytest.approx(ring_frequency(sh, n), rel=1e-3)


def test_donnell_misses_the_ring_mode_for_n_2() -> None:
    """Why Love's kinematics: Donnell's curvature (no v) overestimates the n = 2 ring frequency by 33 %."""
    sh = Shell(L=2000.0, **PILE)
    ratio = natural_frequencies(sh, 1, 2, "donnell")[0] / ring_frequency(sh, 2)
    assert ratio == pytest.approx(4 / 3, rel=2e-3)  # n^2/(n^2-1) for n = 2 in the inextensional limit


def test_n1_is_the_euler_beam_and_n0_the_breathing_ring() -> None:
    sh = Shell(L=60.0, **PILE)
    k = math.pi / sh.L
    beam = k**2 * math.sqrt(sh.E * sh.R**2 / (2 * sh.rho))  # EI/(rho A) = E R^2 / 2 for a thin tube
    assert natural_frequencies(sh, 1, 1)[0] == pytest.approx(beam, rel=2e-3)
    # long shell, n = 0: the radial (hoop) mode at Omega^2 = rho (1 - nu^2) R^2 w^2 / E = 1 (the slow
    # axial motion of m = 1 cannot follow at this frequency, so the hoop strain is in plane strain)
    breathing = math.sqrt(sh.E / (sh.rho * (1 - sh.nu**2))) / sh.R
    f0 = natural_frequencies(sh, 1, 0)
    assert np.min(np.abs(f0 / breathing - 1)) < 1e-3


def test_modal_matrix_symmetric_positive_definite() -> None:
    sh = Shell(L=5.0, **PILE)
    S = modal_matrix(sh, np.arange(1, 40)[:, None], np.arange(0, 30)[None, :])
    np.testing.assert_array_equal(S, np.swapaxes(S, -1, -2))
    assert np.all(np.linalg.eigvalsh(S) > 0)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_static_long_shell_ring_load_is_ring_theory(n: int) -> None:
    sh = Shell(L=2000.0, **PILE)
    S = modal_matrix(sh, np.array(1), np.array(n))
    k_radial = 1.0 / np.linalg.inv(S)[2, 2]  # pressure per radial amplitude of mode (1, n)
    assert k_radial == pytest.approx(ring_stiffness(sh, n), rel=1e-3)


def test_load_series_integrates_to_one() -> None:
    sh = Shell(L=10.0, **PILE)
    m, n, p = load_coefficients(sh, 200000, 0, a=3.0)
    k = m * math.pi / sh.L
    total = np.sum(p[:, 0] * 2 * math.pi * sh.R * (1 - np.cos(k * sh.L)) / k)
    assert total == pytest.approx(1.0, abs=2e-5)


def test_load_series_reproduces_the_patch_pressure() -> None:
    sh = Shell(L=10.0, **PILE)
    alpha = math.radians(3.0)
    m, n, p = load_coefficients(sh, 4000, 400, a=5.0, alpha=alpha)
    z, t = 5.0, alpha / 3
    val = np.sin(m * math.pi * z / sh.L) @ p @ np.cos(n * t)
    assert val == pytest.approx(math.cos(math.pi * t / (2 * alpha)) ** 2 / (alpha * sh.R), rel=2e-3)


def test_stiffness_changes_sign_through_the_first_n2_resonance() -> None:
    sh = Shell(L=5.0, **PILE)
    w = natural_frequencies(sh, 1, 2)[0]
    K = radial_stiffness(sh, [0.0, w * (1 - 1e-6), w * (1 + 1e-6)], M=100, N=40)
    assert K[0] > 0 and K[1] > 0 and K[2] < 0  # dynamic stiffness through zero at the resonance
    assert abs(K[1]) < 1e-3 * K[0]
