"""Soil reactions on a pile: Novak's plane-strain shaft impedances and the tip disk.

Thesis "Structural vibrations induced by pile driving", section 3.3 (eq. 3.49-3.59), with
the corrections listed (and argued) in docs/physics.md:

* dimensionless frequency ``a0 = r0 * omega / V_s``;
* vertical shaft reaction per metre ``q = G (S_w1 + i S_w2) w`` (eq. 3.54) with Novak's
  ``S_w1``, ``S_w2`` (eq. 3.55-3.56), linearised at one frequency:
  spring ``k = G S_w1(a0)`` and dashpot ``c = G S_w2(a0) / omega`` (eq. 3.57-3.58);
* lateral shaft reaction per metre ``q = G (S_u1 + i S_u2) u`` (eq. 3.49); eq. 3.50 has
  misprints, so the plane-strain solution of Novak, Nogami and Aboul-Ella (1978) in
  modified Bessel functions is used instead; spring ``k = G S_u1``, dashpot
  ``c = G S_u2 / omega`` (eq. 3.51-3.52);
* pile tip as a rigid massless disk on an elastic half-space, Lysmer's analog
  ``k = 4 G r0 / (1 - nu)``, ``c = 3.4 r0^2 sqrt(G rho_s) / (1 - nu)`` (eq. 3.59 with the
  radius, not the diameter).

Time convention: harmonic motion ``exp(i omega t)``; outgoing waves are
``H^(2)(omega r / V)`` or equivalently ``K_n(i omega r / V)``.  All functions are plain and
vectorised over ``a0``; :class:`SoilProfile` is the frozen record the pile component uses.
"""

from __future__ import annotations

import math

import attrs
import numpy as np
from numpy.typing import ArrayLike
from scipy import special

from .checks import SpecError, in_range, non_negative, positive

__all__ = [
    "dimensionless_frequency",
    "novak_vertical",
    "novak_lateral",
    "shaft_vertical",
    "shaft_lateral",
    "tip_disk",
    "SoilProfile",
]


def dimensionless_frequency(r0: float, omega: ArrayLike, V_s: float) -> np.ndarray:
    """``a0 = r0 omega / V_s`` (eq. 3.50's ``r0 omega sqrt(rho_s/G)`` is the same)."""
    return np.asarray(r0 * np.asarray(omega, float) / V_s)


def novak_vertical(a0: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Novak's vertical plane-strain stiffness and damping parameters ``(S_w1, S_w2)``.

    Eq. 3.55-3.56::

        S_w1 = 2 pi a0 (J1 J0 + Y1 Y0) / (J0^2 + Y0^2),   S_w2 = 4 / (J0^2 + Y0^2)

    (Bessel functions of argument ``a0``).  Equivalent to ``2 pi a0 H1^(2)(a0)/H0^(2)(a0)``:
    the reaction of a thin soil layer to an outgoing cylindrical shear wave.  ``a0 > 0``.
    """
    a = np.asarray(a0, float)
    if np.any(~np.isfinite(a)) or np.any(a <= 0):
        raise ValueError(f"novak_vertical: a0 = {a0!r}; expected finite values > 0")
    j0, j1, y0, y1 = special.j0(a), special.j1(a), special.y0(a), special.y1(a)
    den = j0 * j0 + y0 * y0
    return 2.0 * np.pi * a * (j1 * j0 + y1 * y0) / den, 4.0 / den


def novak_lateral(a0: ArrayLike, nu: float) -> tuple[np.ndarray, np.ndarray]:
    """Lateral plane-strain parameters ``(S_u1, S_u2)`` of Novak, Nogami and Aboul-Ella (1978).

    With ``b0 = i a0`` (shear waves) and ``c0 = i a0 / eta`` (dilatational waves),
    ``eta = V_p / V_s = sqrt(2 (1 - nu) / (1 - 2 nu))``::

        S_u = pi a0^2 [4 K1(c0) K1(b0) + c0 K0(c0) K1(b0) + b0 K1(c0) K0(b0)]
                      / [c0 K0(c0) K1(b0) + b0 K1(c0) K0(b0) + c0 b0 K0(c0) K0(b0)] * (-1)

    ``S_u1 = Re S_u`` (stiffness), ``S_u2 = Im S_u`` (radiation damping).  At ``a0 = 1``,
    ``nu = 0.4`` this gives 4.11 and 10.65, Novak's published values.
    Replaces eq. 3.50, whose Hankel form has typos.  ``0 <= nu < 0.5``, ``a0 > 0``.
    """
    a = np.asarray(a0, float)
    if np.any(~np.isfinite(a)) or np.any(a <= 0):
        raise ValueError(f"novak_lateral: a0 = {a0!r}; expected finite values > 0")
    if not (0.0 <= nu < 0.5):
        raise ValueError(f"novak_lateral: nu = {nu!r}; expected 0 <= nu < 0.5 (nu = 0.5 is incompressible)")
    eta = math.sqrt(2.0 * (1.0 - nu) / (1.0 - 2.0 * nu))
    b0 = 1j * a
    c0 = 1j * a / eta
    k0b, k1b = special.kv(0, b0), special.kv(1, b0)
    k0c, k1c = special.kv(0, c0), special.kv(1, c0)
    num = 4.0 * k1c * k1b + c0 * k0c * k1b + b0 * k1c * k0b
    den = c0 * k0c * k1b + b0 * k1c * k0b + c0 * b0 * k0c * k0b
    s = -np.pi * a * a * num / den
    return np.real(s), np.imag(s)


def shaft_vertical(G: float, r0: float, V_s: float, frequency: float) -> tuple[float, float]:
    """Vertical shaft spring (N/m per m) and dashpot (N s/m per m) at ``frequency`` (Hz).

    ``k = G S_w1(a0)``, ``c = G S_w2(a0) / omega`` (eq. 3.57-3.58).
    """
    omega = 2.0 * math.pi * frequency
    s1, s2 = novak_vertical(dimensionless_frequency(r0, omega, V_s))
    return float(G * s1), float(G * s2 / omega)


def shaft_lateral(G: float, nu: float, r0: float, V_s: float, frequency: float) -> tuple[float, float]:
    """Lateral shaft spring (N/m per m) and dashpot (N s/m per m) at ``frequency`` (Hz).

    ``k = G S_u1(a0)``, ``c = G S_u2(a0) / omega`` (eq. 3.51-3.52, Novak's form of S_u).
    """
    omega = 2.0 * math.pi * frequency
    s1, s2 = novak_lateral(dimensionless_frequency(r0, omega, V_s), nu)
    return float(G * s1), float(G * s2 / omega)


def tip_disk(G: float, rho_s: float, nu: float, r0: float) -> tuple[float, float]:
    """Pile tip as a rigid disk of radius ``r0`` on a half-space: Lysmer's analog.

    ``k = 4 G r0 / (1 - nu)`` (N/m), ``c = 3.4 r0^2 sqrt(G rho_s) / (1 - nu)`` (N s/m)
    (eq. 3.59 with the radius; the thesis's ``4 G D`` uses the diameter).
    """
    return 4.0 * G * r0 / (1.0 - nu), 3.4 * r0 * r0 * math.sqrt(G * rho_s) / (1.0 - nu)


@attrs.frozen
class SoilProfile:
    """Homogeneous soil around the pile, linearised at ``frequency`` (Hz).

    ``G`` = 0 means no soil (free pile).  When ``G > 0`` the record insists that
    ``G = rho V_s^2`` to within ``rel_tol`` (the thesis's nomenclature has G wrong by 1e3,
    see docs/physics.md), so a mistyped modulus is caught rather than simulated.
    """

    G: float = attrs.field(default=5.769e6, validator=non_negative)
    rho: float = attrs.field(default=1800.0, validator=positive)
    nu: float = attrs.field(default=0.30, validator=in_range(0.0, 0.5, high_open=True))
    V_s: float = attrs.field(default=56.6, validator=positive)
    frequency: float = attrs.field(default=50.0, validator=positive)
    rel_tol: float = attrs.field(default=0.01, validator=positive)

    def __attrs_post_init__(self) -> None:
        if self.G > 0:
            g_from_vs = self.rho * self.V_s**2
            if abs(g_from_vs - self.G) > self.rel_tol * self.G:
                raise SpecError(
                    f"SoilProfile: G = {self.G!r} Pa is inconsistent with rho V_s^2 = {self.rho!r} * "
                    f"{self.V_s!r}^2 = {g_from_vs:.6g} Pa (tolerance {self.rel_tol:.0%}); "
                    f"use G = {g_from_vs:.6g} Pa or V_s = {math.sqrt(self.G / self.rho):.6g} m/s"
                )

    @property
    def omega(self) -> float:
        return 2.0 * math.pi * self.frequency

    def vertical(self, r0: float) -> tuple[float, float]:
        """(k, c) per metre of shaft for a pile of outer radius ``r0``; zeros without soil."""
        if self.G == 0:
            return 0.0, 0.0
        return shaft_vertical(self.G, r0, self.V_s, self.frequency)

    def lateral(self, r0: float) -> tuple[float, float]:
        if self.G == 0:
            return 0.0, 0.0
        return shaft_lateral(self.G, self.nu, r0, self.V_s, self.frequency)

    def tip(self, r0: float) -> tuple[float, float]:
        if self.G == 0:
            return 0.0, 0.0
        return tip_disk(self.G, self.rho, self.nu, r0)
