"""Novak shaft impedances and the tip disk (thesis 3.3; the errata are in docs/physics.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import special

from structural.soil import (
    SoilProfile,
    dimensionless_frequency,
    novak_lateral,
    novak_vertical,
    shaft_lateral,
    shaft_vertical,
    tip_disk,
)

A0 = np.array([0.05, 0.1, 0.3, 0.5, 1.0, 2.0, 2.5, 5.0, 10.0])


def test_lateral_matches_novaks_published_values() -> None:
    # Novak, Nogami and Aboul-Ella (1978), published values at a0 = 1, nu = 0.4
    s1, s2 = novak_lateral(1.0, 0.4)
    assert s1 == pytest.approx(4.1, abs=0.05)
    assert s2 == pytest.approx(10.6, abs=0.1)


@pytest.mark.parametrize("nu", [0.0, 0.25, 0.3, 0.4, 0.45])
def test_lateral_high_frequency_limit_is_radiation_dashpot(nu: float) -> None:
    # a0 -> inf: plane waves leave the pile, c = pi r0 rho (V_s + V_p): S_u2 -> pi a0 (1 + eta)
    eta = math.sqrt(2 * (1 - nu) / (1 - 2 * nu))
    _, s2 = novak_lateral(200.0, nu)
    assert s2 / (math.pi * 200.0 * (1 + eta)) == pytest.approx(1.0, abs=1e-3)


def test_lateral_stiffness_positive_and_damping_increasing() -> None:
    s1, s2 = novak_lateral(A0, 0.3)
    assert np.all(s1 > 0)
    assert np.all(np.diff(s2) > 0)


def test_vertical_equals_hankel_form() -> None:
    # eq. 3.55-3.56 is 2 pi a0 H1(2)(a0) / H0(2)(a0): reaction to an outgoing shear wave
    s1, s2 = novak_vertical(A0)
    ref = 2 * np.pi * A0 * special.hankel2(1, A0) / special.hankel2(0, A0)
    np.testing.assert_allclose(s1, ref.real, rtol=1e-12)
    np.testing.assert_allclose(s2, ref.imag, rtol=1e-12)


def test_vertical_limits() -> None:
    # a0 -> inf: S_w1 -> pi, S_w2 -> 2 pi a0 (dashpot 2 pi r0 rho V_s per metre)
    s1, s2 = novak_vertical(1e3)
    assert s1 == pytest.approx(math.pi, rel=1e-4)
    assert s2 == pytest.approx(2 * math.pi * 1e3, rel=1e-4)
    # Novak's curves: S_w1 rises monotonically from 0 towards pi
    s1, _ = novak_vertical(A0)
    assert np.all(np.diff(s1) > 0) and np.all(s1 < math.pi)


def test_per_metre_coefficients() -> None:
    G, r0, Vs, f = 5.769e6, 0.4572, 56.6, 50.0
    omega = 2 * math.pi * f
    a0 = dimensionless_frequency(r0, omega, Vs)
    assert a0 == pytest.approx(r0 * omega / Vs)
    k, c = shaft_vertical(G, r0, Vs, f)
    s1, s2 = novak_vertical(a0)
    assert k == pytest.approx(G * s1) and c == pytest.approx(G * s2 / omega)
    k, c = shaft_lateral(G, 0.3, r0, Vs, f)
    s1, s2 = novak_lateral(a0, 0.3)
    assert k == pytest.approx(G * s1) and c == pytest.approx(G * s2 / omega)
    # the thesis's pile at 50 Hz: a0 = 2.54, k_v = 1.76e7 N/m per m
    assert a0 == pytest.approx(2.538, abs=1e-3)
    assert shaft_vertical(G, r0, Vs, f)[0] == pytest.approx(1.761e7, rel=1e-3)


def test_tip_disk_lysmer() -> None:
    G, rho, nu, r0 = 5.769e6, 1800.0, 0.3, 0.2
    k, c = tip_disk(G, rho, nu, r0)
    assert k == pytest.approx(4 * G * r0 / (1 - nu))
    assert c == pytest.approx(3.4 * r0**2 * math.sqrt(G * rho) / (1 - nu))


def test_soil_profile_defaults_consistent_and_checks() -> None:
    s = SoilProfile()
    assert s.G == pytest.approx(s.rho * s.V_s**2, rel=1e-3)  # 5.769 MPa, not the nomenclature's 5,769 Pa
    with pytest.raises(ValueError, match="inconsistent"):
        SoilProfile(G=5769.0)
    with pytest.raises(ValueError, match=r"SoilProfile.G = -1.0: expected a finite number >= 0"):
        SoilProfile(G=-1.0)
    with pytest.raises(ValueError, match="nu"):
        SoilProfile(nu=0.5)
    assert SoilProfile(G=0.0).vertical(0.45) == (0.0, 0.0)


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="a0"):
        novak_vertical(0.0)
    with pytest.raises(ValueError, match="nu"):
        novak_lateral(1.0, 0.5)
