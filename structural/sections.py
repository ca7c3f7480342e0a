"""Materials and prismatic cross-sections: the one record every rod, beam and frame uses.

Local axes of a member: x along it, y and z across.  ``Iy`` is the second moment of area
about the local y axis (bending in the x-z plane, shear along z) and ``Iz`` about the local
z axis (bending in the x-y plane, shear along y).  ``kappa_y`` and ``kappa_z`` are the
Timoshenko shear coefficients for shear along y and z, so the shear areas are
``kappa_y A`` and ``kappa_z A``.  ``Ip = Iy + Iz`` is the polar moment of area (rotary
inertia of torsion, Rayleigh-Love radial inertia of a rod); ``J`` is St Venant's torsion
constant (equal to ``Ip`` for a circular tube only); ``Cw`` the warping constant of the
flange-bending (Vlasov) torsion.

Shear coefficients follow Cowper (1966), "The shear coefficient in Timoshenko's beam
theory", J. Appl. Mech. 33: for a hollow circle with ``m = r_i / r_o``

    kappa = 6 (1 + nu) (1 + m^2)^2 / ((7 + 6 nu)(1 + m^2)^2 + (20 + 12 nu) m^2),

which tends to ``2 (1 + nu) / (4 + 3 nu)`` for a thin tube and to ``6 (1 + nu) / (7 + 6 nu)``
for a solid circle; for a doubly symmetric I-section with ``m = 2 b t_f / (h t_w)`` and
``n = b / h`` (shear along the web)

    kappa = 10 (1 + nu)(1 + 3m)^2 / ((12 + 72m + 150m^2 + 90m^3)
            + nu (11 + 66m + 135m^2 + 90m^3) + 10 n^2 ((3 + nu) m + 3 m^2)).

Across the flanges (shear parallel to them) the flanges act as two rectangles: ``kappa``
is ``5/6`` of the flanges' share of the area.
"""

from __future__ import annotations

import math

import attrs

from .checks import SpecError, in_range, non_negative, positive

__all__ = ["Material", "Section", "STEEL", "tube", "solid_circle", "plate_girder", "INCH"]

INCH = 0.0254


@attrs.frozen
class Material:
    """Linear elastic isotropic material: Young's modulus (Pa), Poisson's ratio, density (kg/m3)."""

    E: float = attrs.field(validator=positive)
    nu: float = attrs.field(validator=in_range(0.0, 0.5, high_open=True))
    rho: float = attrs.field(validator=positive)

    @property
    def G(self) -> float:
        """Shear modulus E / (2 (1 + nu)) (Pa)."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def wave_speed(self) -> float:
        """Bar wave speed sqrt(E / rho) (m/s)."""
        return math.sqrt(self.E / self.rho)


STEEL = Material(E=210e9, nu=0.3, rho=7850.0)


@attrs.frozen
class Section:
    """Cross-section properties (SI: m2, m4, m6); see the module docstring for the axes.

    ``outer_diameter`` and ``wall`` are set for tubes (the soil, water and contact models
    need them) and NaN otherwise.
    """

    name: str
    A: float = attrs.field(validator=positive)
    Iy: float = attrs.field(validator=positive)
    Iz: float = attrs.field(validator=positive)
    J: float = attrs.field(validator=positive)
    kappa_y: float = attrs.field(validator=in_range(0.0, 1.0, low_open=True))
    kappa_z: float = attrs.field(validator=in_range(0.0, 1.0, low_open=True))
    Cw: float = attrs.field(default=0.0, validator=non_negative)
    outer_diameter: float = math.nan
    wall: float = math.nan

    @property
    def Ip(self) -> float:
        """Polar moment of area Iy + Iz (m4)."""
        return self.Iy + self.Iz

    @property
    def shear_area_y(self) -> float:
        return self.kappa_y * self.A

    @property
    def shear_area_z(self) -> float:
        return self.kappa_z * self.A

    @property
    def inner_diameter(self) -> float:
        return self.outer_diameter - 2.0 * self.wall

    def mass_per_length(self, material: Material) -> float:
        """rho A (kg/m)."""
        return material.rho * self.A

    def impedance(self, material: Material) -> float:
        """Axial impedance EA / c = A sqrt(E rho) (N s/m)."""
        return self.A * math.sqrt(material.E * material.rho)


def _cowper_tube(m: float, nu: float) -> float:
    q = (1.0 + m * m) ** 2
    return 6.0 * (1.0 + nu) * q / ((7.0 + 6.0 * nu) * q + (20.0 + 12.0 * nu) * m * m)


def tube(outer_diameter: float, wall: float, nu: float = 0.3, name: str = "tube") -> Section:
    """Circular hollow section of outer diameter and wall thickness (m); solid when wall = D/2."""
    if not (math.isfinite(outer_diameter) and outer_diameter > 0):
        raise SpecError(f"tube {name!r}: outer_diameter = {outer_diameter!r} m; expected a finite number > 0")
    if not (math.isfinite(wall) and 0 < wall <= outer_diameter / 2):
        raise SpecError(
            f"tube {name!r}: wall = {wall!r} m; expected 0 < wall <= outer_diameter/2 = {outer_diameter / 2!r} m"
        )
    r_o = outer_diameter / 2.0
    r_i = r_o - wall
    A = math.pi * (r_o**2 - r_i**2)
    I = math.pi / 4.0 * (r_o**4 - r_i**4)  # noqa: E741 - the second moment about a diameter
    kappa = _cowper_tube(r_i / r_o, nu)
    return Section(name, A, I, I, 2.0 * I, kappa, kappa, 0.0, outer_diameter, wall)


def solid_circle(area: float, nu: float = 0.3, name: str = "solid") -> Section:
    """Solid circular section of the given area (m2)."""
    if not (math.isfinite(area) and area > 0):
        raise SpecError(f"solid_circle {name!r}: area = {area!r} m2; expected a finite number > 0")
    d = math.sqrt(4.0 * area / math.pi)
    I = area * area / (4.0 * math.pi)  # noqa: E741 - exact in the given area
    kappa = _cowper_tube(0.0, nu)
    return Section(name, area, I, I, 2.0 * I, kappa, kappa, 0.0, d, d / 2.0)


def plate_girder(height: float, flange_width: float, flange_thickness: float, web_thickness: float,
                 nu: float = 0.3, name: str = "girder") -> Section:
    """Doubly symmetric welded I-girder; the web along local z (strong axis = local y).

    ``height`` is the overall depth; the web's clear height is ``height - 2 flange_thickness``.
    J is the thin-walled open-section value ``sum b t^3 / 3`` over the three plates (with the
    plate lengths between the flange mid-planes) and ``Cw = Iz h0^2 / 4``, ``h0`` the
    distance between flange mid-planes.
    """
    h, b, tf, tw = height, flange_width, flange_thickness, web_thickness
    for label, v in (("height", h), ("flange_width", b), ("flange_thickness", tf), ("web_thickness", tw)):
        if not (math.isfinite(v) and v > 0):
            raise SpecError(f"plate_girder {name!r}: {label} = {v!r} m; expected a finite number > 0")
    if 2 * tf >= h:
        raise SpecError(f"plate_girder {name!r}: flange_thickness = {tf!r} m; expected < height/2 = {h / 2!r} m")
    if tw > b:
        raise SpecError(f"plate_girder {name!r}: web_thickness = {tw!r} m; expected <= flange_width = {b!r} m")
    hw = h - 2.0 * tf
    h0 = h - tf
    A_f = b * tf
    A = 2.0 * A_f + hw * tw
    Iy = tw * hw**3 / 12.0 + 2.0 * (b * tf**3 / 12.0 + A_f * (h0 / 2.0) ** 2)
    Iz = 2.0 * tf * b**3 / 12.0 + hw * tw**3 / 12.0
    J = (2.0 * b * tf**3 + h0 * tw**3) / 3.0
    Cw = Iz * h0**2 / 4.0
    m = 2.0 * b * tf / (h * tw)
    n = b / h
    kappa_z = (10.0 * (1.0 + nu) * (1.0 + 3.0 * m) ** 2) / (
        (12.0 + 72.0 * m + 150.0 * m**2 + 90.0 * m**3)
        + nu * (11.0 + 66.0 * m + 135.0 * m**2 + 90.0 * m**3)
        + 10.0 * n**2 * ((3.0 + nu) * m + 3.0 * m**2)
    )
    kappa_y = 5.0 / 6.0 * (2.0 * A_f) / A
    return Section(name, A, Iy, Iz, J, kappa_y, kappa_z, Cw)
