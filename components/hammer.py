"""Hydraulic hammer: ram, casing and anvil (thesis section 3.2, eq. 3.17-3.27, Appendix B.1).

Physics
-------
* Ram in three sections R1-R3 and casing in two sections H1 (upper casing) and H2 (hammer
  sleeve) are Rayleigh-Love rods (eq. 3.17), discretised along z by the finite-difference
  scheme of Appendix B (eq. B.8, B.19-B.22, B.27) as assembled in :mod:`components.rods`.
  ``rigid_ram=True`` replaces the ram rod by one rigid mass (used for verification).
* The anvil is a lumped mass joined by non-tension springs (eq. 3.18) to the ram bottom
  (k_A, eq. 3.20), to the follower top (k_A) and to the casing shoulder between H1 and H2
  (k_H, eq. 3.24).  Compression positive, z down::

      P_RA = k_A (w_R3 - w_A)   if > 0   ram on anvil
      F    = k_A (w_A - w_F0)   if > 0   anvil on follower  (the output F_head)
      P_H  = k_H (w_H1 - w_A)   if > 0   casing shoulder on anvil

  The thesis has no dashpot at these interfaces; none is modelled.
* Blow (eq. 3.25-3.27): the ram starts undeformed, just touching the anvil, with
  ``v0 = sqrt(2 E_blow / m_ram)`` along its whole length.  Everything else starts at rest
  in static equilibrium under gravity.
* Second impact (sections 3.2 and 4.3): by default the hydraulics catch the ram once it
  has left the anvil: once the ram-anvil contact, having been closed, is open while the ram
  as a whole (its momentum over its mass) moves slower than the anvil, the ram-anvil spring
  transmits nothing any more; the ram flies on freely (its kinetic energy stays in the
  hammer's energy).  The velocity condition keeps a momentary opening of the end node
  (ringing on coarse meshes while the ram still drives the anvil) from ending the blow.
  ``second_impact=True`` lets the ram bounce freely.
* Lateral excitation (eq. 3.10 and the end of 3.2): ``Q = F_head sin(alpha)`` at the
  follower top, in the horizontal direction ``azimuth`` (from x towards y):
  ``Q_head_x = Q cos(azimuth)``, ``Q_head_y = Q sin(azimuth)``, during the *first blow*
  only.  The first blow lasts from t = 0 until the anvil-follower contact first opens
  after the ram has made contact with the anvil; from then on Q = 0 (the thesis uncouples
  shear from normal force "as the contact between the anvil and follower is lost").
  Q is taken literally from eq. 3.10 with the total F_head, so at t = 0 it already carries
  ``F_static sin(alpha)`` (the static load is under 1 % of the blow's peak).
* The casing's lateral inertia (section 3.2.2) belongs with the pile's lateral beam:
  :meth:`Hammer.lateral_properties` returns a frozen record of the casing sections
  (mass, rotary inertia, EI, z positions) and the masses attached to it (ram sections,
  anvil) for a scenario to hand to the pile component.

What rests on what at t = 0 (eq. 3.27)
--------------------------------------
The casing rests with its shoulder (the plate between H1 and H2) on the anvil (section
3.2.1: "rests on the anvil in the static situation"), the anvil rests on the follower
top.  The ram is in flight: it touches the anvil with zero force at t = 0 and is not part
of the static load.  So the static load on the follower is
``F_static = (m_anvil + m_casing) g`` and ``F_head`` equals it right after ``setup()``.
``initialise()`` places the anvil at ``w_head + F_static / k_A``, the casing in its
static shape hanging on the shoulder spring (H1 compressed by its own weight, H2 hanging
in tension), and the ram rigidly at the anvil's position.  With that, nothing but the ram
moves at t = 0.

Defaults (thesis nomenclature, Table 4.4 and GUIDE.md)
------------------------------------------------------
Ram areas 0.028 / 0.173 / 0.049 m2, lengths 2.0 / 2.5 / 2.0 m (4575 kg); casing lengths
7.5 / 2.0 m, diameters 0.55 / 1.03 m.  The casing walls are not given in the thesis; both
are set to 29 mm so that the whole hammer (ram 4575 kg + anvil 938 kg + casing 4200 kg)
weighs 9.71 t, as an IHC S-90 (about 9.7 t).  k_A = 57.8 GN/m and E_blow = 24 kJ as in
Table 4.4 (the nomenclature's 9.0e10 N/m and 72 kJ are the other values in use).  k_H is
not given either: it defaults to the same 57.8 GN/m.  alpha defaults to 1 degree (not
given in the thesis; its misalignment case uses 1 degree of inclination).

Units: ``alpha`` and ``azimuth`` are radians (SI port metadata); alpha is validated to
lie in [0, 10] degrees and the error message says so in both units.

Time integration
----------------
Explicit central differences (staggered leapfrog), consistent with the framework: with
the inputs at t_n, ``F_head(t_n) = k_A max(0, w_A(t_n) - w_head(t_n))`` depends directly
on ``w_head`` (declared feedthrough) and the state advances t_n -> t_n + h.  The mass
matrix is the tridiagonal Rayleigh-Love mass (block diagonal over ram, casing, anvil);
its inverse is precomputed, so one step is one small dense matrix-vector product:
``a = G [w; P_RA; P_H; F; 1]`` with ``G = M^-1 [-K | b_RA | b_H | b_F | f_g]``.

``substeps`` (default 1) splits each macro step into that many equal internal leapfrog
steps with the follower top extrapolated linearly from the inputs at t_n
(``w_F0(t_n + s) = w_head + s v_head``); ``v_head`` is used for nothing else.  A step is a
pure function of (state, w_head(t_n), v_head(t_n), h).  ``max_step()`` is
``substeps * 2 / omega_max`` with omega_max the highest frequency of the hammer with all
three contacts closed and the follower top held (the stiffest configuration of the
non-tension springs).

Monitoring
----------
Velocities at t_n are the explicit second-order estimate ``v_{n-1/2} + (h/2) a_n``.
Energies (J): ``E_ram_kin`` ram kinetic, ``E_kin`` all kinetic (ram, casing, anvil; with
the Rayleigh-Love radial inertia), ``E_strain`` rods plus the three contact springs,
``E_pot`` gravity potential relative to the initial positions, ``W_follower`` work done on
the follower top by F_head (trapezoidal rule over the communication points,
``sum (F_n + F_n+1)/2 (w_head,n+1 - w_head,n)``).  With damping absent, energy closes:
``E_kin + E_strain + E_pot + W_follower = E_ram_kin(0) + E_strain(0)``.

Cost
----
The monitoring needs three more small matrix products on ``X = [w, P, 1, 1, v]``
(``R (X * (S X))`` gives every energy and the ram momentum at once); numpy call overhead,
not arithmetic, dominates at this size.  About 14 us per macro step at the default mesh
(67 degrees of freedom) on the project machine: ``benchmarks/hammer_step.py``.
"""

from __future__ import annotations

import math
from typing import Any

import attrs
import numpy as np

from cosim.component import Component, component
from cosim.errors import ParameterError
from cosim.ports import Causality, finite, input_port, non_negative, output_port, parameter, positive

from .rods import RodMesh, RodSection, mesh_rod, solid_circle, stable_step, tube

__all__ = [
    "Hammer",
    "HammerModel",
    "HammerSpec",
    "LateralSection",
    "PointMass",
    "HammerLateral",
    "ALPHA_MAX_DEG",
]

ALPHA_MAX_DEG = 10.0


# --------------------------------------------------------------------------- validators
def _alpha_range(instance: Any, attribute: attrs.Attribute, value: Any) -> None:
    v = float(value)
    hi = math.radians(ALPHA_MAX_DEG)
    if not (math.isfinite(v) and 0.0 <= v <= hi * (1 + 1e-12)):
        owner = getattr(instance, "instance_name", None) or type(instance).__name__
        deg = math.degrees(v) if math.isfinite(v) else v
        raise ParameterError(
            f"{owner}: parameter {attribute.name!r} = {value!r} rad ({deg:.4g} deg) is invalid; "
            f"expected a value in [0, {hi:.6g}] rad, i.e. [0, {ALPHA_MAX_DEG:g}] degrees"
        )


def _whole_positive(instance: Any, attribute: attrs.Attribute, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        owner = getattr(instance, "instance_name", None) or type(instance).__name__
        raise ParameterError(
            f"{owner}: parameter {attribute.name!r} = {value!r} is invalid; expected a whole number >= 1"
        )


# --------------------------------------------------------------------------- records
@attrs.frozen
class HammerSpec:
    """Everything :class:`HammerModel` needs; built by :meth:`Hammer.spec` (SI units)."""

    A_R: tuple[float, float, float]
    L_R: tuple[float, float, float]
    L_H: tuple[float, float]
    D_H: tuple[float, float]
    t_H: tuple[float, float]
    m_anvil: float
    k_A: float
    k_H: float
    E: float
    rho: float
    nu: float
    g: float
    E_blow: float
    alpha: float
    azimuth: float
    dz: float
    substeps: int = 1
    second_impact: bool = False
    rigid_ram: bool = False
    anvil_height: float = 0.2
    label: str = "hammer"


@attrs.frozen
class LateralSection:
    """A prismatic casing section for the pile's lateral beam; z down from the follower top."""

    name: str
    z_top: float
    z_bottom: float
    area: float
    I: float  # bending second moment of area (m4)
    E: float
    rho: float

    @property
    def length(self) -> float:
        return self.z_bottom - self.z_top

    @property
    def mass(self) -> float:
        return self.rho * self.area * self.length

    @property
    def EI(self) -> float:
        return self.E * self.I

    @property
    def rotary_inertia_per_length(self) -> float:
        """rho I (kg m): the Rayleigh rotary inertia per unit length (eq. 3.28)."""
        return self.rho * self.I


@attrs.frozen
class PointMass:
    """A mass attached laterally to the casing (ram sections, anvil; eq. 3.34-3.37)."""

    name: str
    z: float
    mass: float


@attrs.frozen
class HammerLateral:
    """Lateral properties of the hammer for the pile's beam (section 3.2.2).

    z is measured down from the follower top (the casing extends above it, z < 0, and its
    sleeve H2 overlaps the follower below it).  ``sections`` are the casing alone (H1, and
    H2 split at the follower top into H2a above and H2b overlapping the follower); the ram
    and anvil ride along laterally as ``point_masses`` at their centres of mass (the thesis
    attaches the ram masses to the casing at section ends, eq. 3.34-3.37, and the anvil at
    z_H2).
    """

    sections: tuple[LateralSection, ...]
    point_masses: tuple[PointMass, ...]

    @property
    def casing_mass(self) -> float:
        return sum(s.mass for s in self.sections)

    @property
    def total_mass(self) -> float:
        return self.casing_mass + sum(p.mass for p in self.point_masses)

    @property
    def centre_of_mass(self) -> float:
        mz = sum(s.mass * 0.5 * (s.z_top + s.z_bottom) for s in self.sections)
        mz += sum(p.mass * p.z for p in self.point_masses)
        return mz / self.total_mass

    def rotary_inertia(self, z_ref: float = 0.0) -> float:
        """Mass moment of inertia (kg m2) about a horizontal axis at depth ``z_ref``.

        Includes each section's own length (rho A L^3 / 12), its cross-section rotary
        inertia (rho I L) and the parallel-axis terms; point masses count as points.
        """
        j = 0.0
        for s in self.sections:
            zc = 0.5 * (s.z_top + s.z_bottom)
            j += s.mass * (s.length**2 / 12.0 + (zc - z_ref) ** 2) + s.rho * s.I * s.length
        for p in self.point_masses:
            j += p.mass * (p.z - z_ref) ** 2
        return j


# --------------------------------------------------------------------------- the model
class HammerModel:
    """State and stepping of the hammer, free of framework code.

    Call order: ``HammerModel(spec)`` -> ``initialise(w_head)`` -> repeat
    { ``evaluate(w_head)`` (optional, fills the monitoring attributes),
    ``step(h, w_head, v_head)`` }.  ``force(w_head)`` is F_head at the current state.
    ``step`` is a pure function of (state, w_head, v_head, h): ``evaluate`` only caches the
    acceleration at t_n for the first kick of the next step, which ``step`` reuses only
    when state and w_head are unchanged (bitwise the same result as recomputing).
    """

    # ------------------------------------------------------------------ build
    def __init__(self, spec: HammerSpec):
        self.spec = spec
        s = spec
        lab = s.label
        for i, (D, t) in enumerate(zip(s.D_H, s.t_H), start=1):
            if not t < D / 2.0:
                raise ParameterError(
                    f"{lab}: parameter 't_H{i}' = {t!r} m is invalid for D_H{i} = {D!r} m; "
                    f"expected a wall thickness below D_H{i}/2 = {D / 2:g} m"
                )
        ram_sections = tuple(
            RodSection(f"R{i + 1}", L, *solid_circle(A), s.E, s.rho, s.nu)
            for i, (A, L) in enumerate(zip(s.A_R, s.L_R))
        )
        cas_sections = tuple(
            RodSection(f"H{i + 1}", L, *tube(D, t), s.E, s.rho, s.nu)
            for i, (L, D, t) in enumerate(zip(s.L_H, s.D_H, s.t_H))
        )
        self.ram_sections = ram_sections
        self.casing_sections = cas_sections
        self.m_ram = sum(r.mass for r in ram_sections)
        self.m_casing = sum(c.mass for c in cas_sections)
        self.m_anvil = s.m_anvil
        self.v0 = math.sqrt(2.0 * s.E_blow / self.m_ram)  # eq. 3.25
        self.F_static = (s.m_anvil + self.m_casing) * s.g  # casing on anvil on follower

        # ram block
        if s.rigid_ram:
            self.ram_mesh: RodMesh | None = None
            M_R = np.array([[self.m_ram]])
            K_R = np.zeros((1, 1))
            fg_R = np.array([self.m_ram * s.g])
        else:
            self.ram_mesh = mesh_rod(ram_sections, s.dz)
            M_R = self.ram_mesh.mass_matrix()
            K_R = self.ram_mesh.stiffness_matrix()
            fg_R = self.ram_mesh.gravity_load(s.g)
        self.casing_mesh = mesh_rod(cas_sections, s.dz)
        M_C = self.casing_mesh.mass_matrix()
        K_C = self.casing_mesh.stiffness_matrix()
        fg_C = self.casing_mesh.gravity_load(s.g)

        nR, nC = M_R.shape[0], M_C.shape[0]
        n = nR + nC + 1
        self.n, self.nR, self.nC = n, nR, nC
        self.iR = nR - 1  # ram bottom (R3 end)
        self.iS = nR + self.casing_mesh.section_nodes[0][1]  # casing shoulder H1/H2
        self.iA = n - 1  # anvil
        M = np.zeros((n, n))
        K = np.zeros((n, n))
        M[:nR, :nR] = M_R
        K[:nR, :nR] = K_R
        M[nR : nR + nC, nR : nR + nC] = M_C
        K[nR : nR + nC, nR : nR + nC] = K_C
        M[-1, -1] = s.m_anvil
        self.M, self.K = M, K
        self.f_g = np.concatenate([fg_R, fg_C, [s.m_anvil * s.g]])
        Minv = np.zeros((n, n))
        Minv[:nR, :nR] = np.linalg.inv(M_R)
        Minv[nR : nR + nC, nR : nR + nC] = np.linalg.inv(M_C)
        Minv[-1, -1] = 1.0 / s.m_anvil
        # contact load vectors for unit compressive forces (z down)
        b_ra = np.zeros(n)
        b_ra[self.iR] = -1.0
        b_ra[self.iA] = 1.0
        b_sh = np.zeros(n)
        b_sh[self.iS] = -1.0
        b_sh[self.iA] = 1.0
        b_f = np.zeros(n)
        b_f[self.iA] = -1.0
        B = np.column_stack([-K, b_ra, b_sh, b_f, self.f_g])
        self.G = Minv @ B  # a = G @ [w; P_RA; P_H; F; 1]
        # stability: all contacts closed, follower top held
        K_closed = K.copy()
        for i, j, k in ((self.iR, self.iA, s.k_A), (self.iS, self.iA, s.k_H)):
            K_closed[i, i] += k
            K_closed[j, j] += k
            K_closed[i, j] -= k
            K_closed[j, i] -= k
        K_closed[self.iA, self.iA] += s.k_A
        self.h_stable = stable_step(M, K_closed)  # per internal step
        self.m_row = M_R.sum(axis=0)  # momentum of the ram = m_row @ v_ram
        # Monitoring in three matrix products on X = [w, P_RA, P_H, F, 1, 1, v]:
        # X * (S X) holds w*(K w), f_g.w, ram momentum and v*(M v); R sums them up.
        nx = 2 * n + 5
        S = np.zeros((nx, nx))
        S[:n, :n] = K
        S[n + 3, :n] = self.f_g
        S[n + 4, n + 5 : n + 5 + nR] = self.m_row
        S[n + 5 :, n + 5 :] = M
        R = np.zeros((5, nx))
        R[0, :n] = 0.5  # rod strain energy
        R[1, n + 5 :] = 0.5  # kinetic energy, all
        R[2, n + 5 : n + 5 + nR] = 0.5  # kinetic energy, ram
        R[3, n + 3] = 1.0  # f_g . w
        R[4, n + 4] = 1.0  # ram momentum
        self.S, self.R = S, R
        self._SX = np.zeros(nx)
        self._e5 = np.zeros(5)

        self._sin_a = math.sin(s.alpha)
        self._cos_az = math.cos(s.azimuth)
        self._sin_az = math.sin(s.azimuth)
        self.initialise(0.0)

    # ------------------------------------------------------------------ state
    def initialise(self, w_head: float) -> None:
        """Static equilibrium on a follower top at ``w_head`` (eq. 3.27); ram at v0 (eq. 3.26)."""
        s = self.spec
        n, nR, nC = self.n, self.nR, self.nC
        z_a = w_head + self.F_static / s.k_A
        # casing resting on its shoulder spring: (K_C + k_H e e^T) w = f_g + k_H z_a e
        K_C = self.K[nR : nR + nC, nR : nR + nC].copy()
        e = self.iS - nR
        K_C[e, e] += s.k_H
        rhs = self.f_g[nR : nR + nC].copy()
        rhs[e] += s.k_H * z_a
        w_c = np.linalg.solve(K_C, rhs)
        self.X = np.zeros(2 * n + 5)  # [w, P_RA, P_H, F, 1, 1, v-monitor]
        self.X[n + 3] = 1.0
        self.X[n + 4] = 1.0
        self._views()
        self.y[:nR] = z_a
        self.y[nR : nR + nC] = w_c
        self.y[self.iA] = z_a
        self.w_init = self.w.copy()
        self.v0_vec = np.zeros(n)
        self.v0_vec[:nR] = self.v0
        self.u: np.ndarray | None = None  # delta * v_{n-1/2}; None before the first step
        self.delta: float | None = None
        self.Gd2: np.ndarray | None = None
        self.tmp = np.zeros(n)
        self.ram_made = False
        self.ram_released = False
        self.blow_over = False
        self.W = 0.0
        self.F_prev: float | None = None
        self.wh_prev = 0.0
        self.gen = 0
        self._cache_key: tuple[int, float] | None = None
        self._a_cache = np.zeros(n)
        self._cache_contacts = (0.0, 0.0, 0.0, 0.0, 0.0)
        self.E_pot0 = float(self.f_g @ self.w_init)
        self.evaluate(w_head)
        self.E_strain0 = self.E_strain
        self.E_ram_kin0 = self.E_ram_kin

    def _views(self) -> None:
        n = self.n
        self.y = self.X[: n + 4]  # augmented state [w, P_RA, P_H, F, 1] (G @ y = a)
        self.w = self.X[:n]  # displacements
        self.v_mon = self.X[n + 5 :]  # scratch: scaled velocities at t_n (monitoring)

    def __getstate__(self) -> dict[str, Any]:
        # y, w and v_mon are views into X: rebuild them after copying/pickling
        state = dict(self.__dict__)
        for k in ("y", "w", "v_mon"):
            state.pop(k, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._views()

    def get_state(self) -> dict[str, Any]:
        keys = ("y", "u", "delta", "ram_made", "ram_released", "blow_over", "W", "F_prev", "wh_prev")
        st = {k: getattr(self, k) for k in keys}
        st["y"] = self.y.copy()
        st["u"] = None if self.u is None else self.u.copy()
        return st

    def set_state(self, st: dict[str, Any]) -> None:
        for k, v in st.items():
            if k == "y":
                self.y[...] = v
            else:
                setattr(self, k, v.copy() if isinstance(v, np.ndarray) else v)
        self.Gd2 = None if self.delta is None else self.G * (self.delta * self.delta)
        self.gen += 1
        self._cache_key = None

    # ------------------------------------------------------------------ forces
    def _contacts(self, w_f: float) -> tuple[float, float, float, float, float]:
        """Contact forces at the current displacements with the follower top at ``w_f``.

        Writes P_RA, P_H, F into the augmented state vector; returns
        (P_RA, P_H, F, d_RA, d_AF) with d the spring compressions (may be negative).
        """
        y = self.y
        s = self.spec
        w_a = y[self.iA]
        d_ra = y[self.iR] - w_a
        p_ra = s.k_A * d_ra if (d_ra > 0.0 and not self.ram_released) else 0.0
        d_sh = y[self.iS] - w_a
        p_sh = s.k_H * d_sh if d_sh > 0.0 else 0.0
        d_af = w_a - w_f
        f = s.k_A * d_af if d_af > 0.0 else 0.0
        n = self.n
        y[n] = p_ra
        y[n + 1] = p_sh
        y[n + 2] = f
        return p_ra, p_sh, f, d_ra, d_af

    def force(self, w_head: float) -> float:
        """F_head: force of the anvil on the follower top (N, compression positive)."""
        d = self.y[self.iA] - w_head
        return self.spec.k_A * d if d > 0.0 else 0.0

    def _update_flags(self, d_ra: float, d_af: float) -> None:
        if d_ra > 0.0:
            self.ram_made = True
        elif self.ram_made and not self.ram_released and not self.spec.second_impact:
            # The ram has left the anvil when the contact is open *and* the ram as a whole
            # moves slower than the anvil (section 4.3: "the ram moves down at a slower
            # velocity"); from then on the hydraulics catch it (sections 3.2, 4.3).  The
            # velocity test keeps a momentary opening of the end node (local ringing on
            # coarse meshes, while the ram still drives the anvil) from ending the blow.
            u = self.u
            if u is not None and float(self.m_row @ u[: self.nR]) <= self.m_ram * u[self.iA]:
                self.ram_released = True
        if self.ram_made and d_af <= 0.0:
            self.blow_over = True  # end of the first blow: shear uncoupled from F_head

    # ------------------------------------------------------------------ monitoring
    def evaluate(self, w_head: float) -> None:
        """Outputs at the current communication point for follower top ``w_head``."""
        s = self.spec
        p_ra, p_sh, f, d_ra, d_af = self._contacts(w_head)
        a = self._a_cache
        np.dot(self.G, self.y, out=a)
        self._cache_key = (self.gen, w_head)
        self._cache_contacts = (p_ra, p_sh, f, d_ra, d_af)
        self.F_head = f
        q = f * self._sin_a if not self.blow_over else 0.0
        self.Q = q
        self.Q_x = q * self._cos_az
        self.Q_y = q * self._sin_az
        self.contact_af = f > 0.0
        # velocities at t_n, the explicit second-order estimate v_{n-1/2} + (d/2) a_n,
        # kept scaled by d (u = d v_{n-1/2}) to save operations
        vm = self.v_mon
        if self.u is None:
            np.copyto(vm, self.v0_vec)
            d = 1.0
        else:
            d = self.delta
            np.multiply(a, 0.5 * d * d, out=vm)
            vm += self.u
        SX = self._SX
        np.dot(self.S, self.X, out=SX)
        np.multiply(SX, self.X, out=SX)
        np.dot(self.R, SX, out=self._e5)
        e_rod, e_kin, e_ram, fgw, mom = self._e5.tolist()
        inv_d2 = 1.0 / (d * d)
        self.E_ram_kin = e_ram * inv_d2
        self.E_kin = e_kin * inv_d2
        self.v_ram = mom / (d * self.m_ram)
        self.E_strain = e_rod + 0.5 * (p_ra * p_ra / s.k_A + f * f / s.k_A + p_sh * p_sh / s.k_H)
        self.E_pot = self.E_pot0 - fgw
        if self.F_prev is None:
            self.W_follower = self.W
        else:
            self.W_follower = self.W + 0.5 * (self.F_prev + f) * (w_head - self.wh_prev)

    @property
    def w_anvil(self) -> float:
        return float(self.y[self.iA])

    @property
    def d_ram_anvil(self) -> float:
        """Ram bottom minus anvil displacement (m): > 0 compresses the ram-anvil spring."""
        return float(self.y[self.iR] - self.y[self.iA])

    @property
    def d_casing_anvil(self) -> float:
        """Casing shoulder minus anvil displacement (m): > 0 compresses the shoulder spring."""
        return float(self.y[self.iS] - self.y[self.iA])

    @property
    def contact_ra(self) -> bool:
        d = self.y[self.iR] - self.y[self.iA]
        return bool(d > 0.0 and not self.ram_released)

    @property
    def contact_sh(self) -> bool:
        return bool(self.y[self.iS] - self.y[self.iA] > 0.0)

    # ------------------------------------------------------------------ stepping
    def max_step(self) -> float:
        return self.spec.substeps * self.h_stable

    def step(self, h: float, w_head: float, v_head: float) -> None:
        """Advance t_n -> t_n + h with the follower top ``w_head + s v_head`` (s in [0, h))."""
        n_sub = self.spec.substeps
        dl = h / n_sub
        if not dl <= self.h_stable * (1.0 + 1e-12):  # tolerance: h = max_step() passes
            raise ParameterError(
                f"{self.spec.label}: step h = {h!r} s ({n_sub} internal step(s) of {dl:.6g} s) is above the "
                f"stable limit {self.h_stable:.6g} s per internal step for dz = {self.spec.dz:g} m, "
                f"k_A = {self.spec.k_A:g} N/m, m_anvil = {self.spec.m_anvil:g} kg; use h <= "
                f"{self.max_step():.6g} s or more substeps"
            )
        if dl != self.delta:
            if self.u is not None:
                self.u *= dl / self.delta
            self.delta = dl
            self.Gd2 = self.G * (dl * dl)
        n = self.n
        y = self.y
        w = self.w
        Gd2 = self.Gd2
        tmp = self.tmp
        # work on the follower up to t_n (trapezoidal rule over communication points)
        if self._cache_key is not None and self._cache_key == (self.gen, w_head):
            p_ra, p_sh, f, d_ra, d_af = self._cache_contacts
            y[n] = p_ra
            y[n + 1] = p_sh
            y[n + 2] = f
            np.multiply(self._a_cache, dl * dl, out=tmp)
        else:
            # same arithmetic as evaluate() + cache, so the result never depends on
            # whether the master called evaluate() before the step
            p_ra, p_sh, f, d_ra, d_af = self._contacts(w_head)
            np.dot(self.G, y, out=self._a_cache)
            np.multiply(self._a_cache, dl * dl, out=tmp)
        self._cache_key = None
        if self.F_prev is not None:
            self.W += 0.5 * (self.F_prev + f) * (w_head - self.wh_prev)
        self.F_prev = f
        self.wh_prev = w_head
        self._update_flags(d_ra, d_af)
        # first internal step (kick with the acceleration at t_n, then drift)
        if self.u is None:
            self.u = self.v0_vec * dl + 0.5 * tmp
        else:
            self.u += tmp
        u = self.u
        w += u
        for j in range(1, n_sub):
            p_ra, p_sh, f, d_ra, d_af = self._contacts(w_head + (j * dl) * v_head)
            self._update_flags(d_ra, d_af)
            np.dot(Gd2, y, out=tmp)
            u += tmp
            w += u
        self.gen += 1

    # ------------------------------------------------------------------ lateral
    def lateral(self) -> HammerLateral:
        """Casing sections and attached masses for the pile's lateral beam (section 3.2.2)."""
        s = self.spec
        L1, L2 = s.L_H
        ha = s.anvil_height
        if not ha < L2:
            raise ParameterError(
                f"{s.label}: parameter 'anvil_height' = {ha!r} m is invalid; expected a value below "
                f"L_H2 = {L2!r} m (the sleeve H2 must reach past the anvil onto the follower)"
            )
        z_shoulder = -ha  # the anvil sits between the shoulder and the follower top
        z_top = z_shoulder - L1
        z_bot = z_shoulder + L2
        secs = []
        for name, zt, zb, D, t in (
            ("H1", z_top, z_shoulder, s.D_H[0], s.t_H[0]),
            ("H2a", z_shoulder, 0.0, s.D_H[1], s.t_H[1]),
            ("H2b", 0.0, z_bot, s.D_H[1], s.t_H[1]),
        ):
            if zb - zt <= 0.0:
                continue
            area, polar = tube(D, t)
            secs.append(LateralSection(name, zt, zb, area, polar / 2.0, s.E, s.rho))
        pts = []
        z = z_shoulder  # ram bottom at the shoulder (z_H1 ~ z_R3, section 3.2.2)
        for r in reversed(self.ram_sections):
            pts.append(PointMass(r.name, z - 0.5 * r.length, r.mass))
            z -= r.length
        pts.reverse()
        pts.append(PointMass("anvil", -0.5 * ha, s.m_anvil))
        return HammerLateral(tuple(secs), tuple(pts))


# --------------------------------------------------------------------------- the component
@component
class Hammer(Component):
    """IHC S-90-like hydraulic hammer on the follower top (thesis section 3.2).

    A thin wrapper of :class:`HammerModel`: ``setup`` builds the model from the parameters,
    ``initialise`` places it in static equilibrium on the current ``w_head`` (eq. 3.27),
    ``evaluate`` refreshes F_head (eq. 3.18, anvil-follower spring) and the monitoring
    outputs, ``do_step`` calls :meth:`HammerModel.step`.  See the module docstring for the
    physics, defaults and conventions (z down, compression positive, SI units).
    """

    description = "Hydraulic hammer: Rayleigh-Love ram and casing, anvil on non-tension springs (thesis 3.2)"

    # ram (eq. 3.17; nomenclature)
    A_R1: float = parameter(0.028, unit="m2", description="ram section R1 (upper) area", validator=positive)
    A_R2: float = parameter(0.173, unit="m2", description="ram section R2 (middle) area", validator=positive)
    A_R3: float = parameter(0.049, unit="m2", description="ram section R3 (lower) area", validator=positive)
    L_R1: float = parameter(2.0, unit="m", description="ram section R1 length", validator=positive)
    L_R2: float = parameter(2.5, unit="m", description="ram section R2 length", validator=positive)
    L_R3: float = parameter(2.0, unit="m", description="ram section R3 length", validator=positive)
    # casing (eq. 3.17; nomenclature; walls chosen for a 9.7 t hammer)
    L_H1: float = parameter(7.5, unit="m", description="upper casing H1 length", validator=positive)
    L_H2: float = parameter(2.0, unit="m", description="hammer sleeve H2 length", validator=positive)
    D_H1: float = parameter(0.55, unit="m", description="upper casing H1 outer diameter", validator=positive)
    D_H2: float = parameter(1.03, unit="m", description="hammer sleeve H2 outer diameter", validator=positive)
    t_H1: float = parameter(0.029, unit="m", description="H1 wall (chosen: hammer 9.7 t)", validator=positive)
    t_H2: float = parameter(0.029, unit="m", description="H2 wall (chosen: hammer 9.7 t)", validator=positive)
    # anvil and interfaces (eq. 3.18, 3.20, 3.24; Table 4.4)
    m_anvil: float = parameter(938.0, unit="kg", description="anvil mass", validator=positive)
    k_A: float = parameter(57.8e9, unit="N/m", description="anvil stiffness (ram-anvil, anvil-follower)", validator=positive)
    k_H: float = parameter(57.8e9, unit="N/m", description="casing shoulder-anvil stiffness", validator=positive)
    anvil_height: float = parameter(0.2, unit="m", description="anvil height (lateral geometry only)", validator=non_negative)
    # material and gravity
    E: float = parameter(2.1e11, unit="Pa", description="steel Young's modulus", validator=positive)
    rho: float = parameter(7800.0, unit="kg/m3", description="steel density", validator=positive)
    nu: float = parameter(0.29, unit="1", description="steel Poisson's ratio (Rayleigh-Love)", validator=non_negative)
    g: float = parameter(9.81, unit="m/s2", description="gravitational acceleration", validator=non_negative)
    # blow (eq. 3.25) and lateral excitation (eq. 3.10)
    E_blow: float = parameter(24e3, unit="J", description="blow energy (ram kinetic energy at impact)", validator=positive)
    alpha: float = parameter(math.radians(1.0), unit="rad", description="out-of-verticality of the blow, 0-10 deg", validator=_alpha_range)
    azimuth: float = parameter(0.0, unit="rad", description="horizontal direction of the shear, from x to y", validator=finite)
    # numerics
    dz: float = parameter(0.25, unit="m", description="target node spacing of ram and casing", validator=positive)
    substeps: int = parameter(1, description="internal leapfrog steps per macro step", validator=_whole_positive)
    second_impact: bool = parameter(False, description="let the ram bounce freely after it left the anvil")
    rigid_ram: bool = parameter(False, description="ram as one rigid mass (verification)")

    # ports
    w_head: float = input_port(0.0, unit="m", description="axial displacement of the follower top (z down)")
    v_head: float = input_port(0.0, unit="m/s", description="axial velocity of the follower top (z down)")
    F_head: float = output_port(0.0, unit="N", description="force of the anvil on the follower top (compression +)", depends_on=("w_head",))
    Q_head_x: float = output_port(0.0, unit="N", description="lateral shear on the follower top, x", depends_on=("w_head",))
    Q_head_y: float = output_port(0.0, unit="N", description="lateral shear on the follower top, y", depends_on=("w_head",))
    v_ram: float = output_port(0.0, unit="m/s", description="ram mean velocity (momentum / mass)", depends_on=("w_head",))
    w_anvil: float = output_port(0.0, unit="m", description="anvil displacement (z down)")
    d_ram_anvil: float = output_port(0.0, unit="m", description="ram bottom minus anvil displacement (> 0: in contact)")
    d_casing_anvil: float = output_port(0.0, unit="m", description="casing shoulder minus anvil displacement (> 0: in contact)")
    contact_ram_anvil: bool = output_port(False, description="ram-anvil spring in compression")
    contact_anvil_follower: bool = output_port(False, description="anvil-follower spring in compression", depends_on=("w_head",))
    contact_casing_anvil: bool = output_port(False, description="casing shoulder-anvil spring in compression")
    first_blow: bool = output_port(True, description="lateral shear coupled to F_head (first blow not over)")
    E_ram_kin: float = output_port(0.0, unit="J", description="ram kinetic energy", depends_on=("w_head",))
    E_kin: float = output_port(0.0, unit="J", description="hammer kinetic energy (ram, casing, anvil)", depends_on=("w_head",))
    E_strain: float = output_port(0.0, unit="J", description="hammer strain energy (rods and contact springs)", depends_on=("w_head",))
    E_pot: float = output_port(0.0, unit="J", description="gravity potential energy relative to t = 0", depends_on=("w_head",))
    W_follower: float = output_port(0.0, unit="J", description="work done by F_head on the follower top", depends_on=("w_head",))

    # ------------------------------------------------------------------ records
    def spec(self) -> HammerSpec:
        """The frozen parameter record the model is built from."""
        return HammerSpec(
            A_R=(self.A_R1, self.A_R2, self.A_R3),
            L_R=(self.L_R1, self.L_R2, self.L_R3),
            L_H=(self.L_H1, self.L_H2),
            D_H=(self.D_H1, self.D_H2),
            t_H=(self.t_H1, self.t_H2),
            m_anvil=self.m_anvil,
            k_A=self.k_A,
            k_H=self.k_H,
            E=self.E,
            rho=self.rho,
            nu=self.nu,
            g=self.g,
            E_blow=self.E_blow,
            alpha=self.alpha,
            azimuth=self.azimuth,
            dz=self.dz,
            substeps=int(self.substeps),
            second_impact=bool(self.second_impact),
            rigid_ram=bool(self.rigid_ram),
            anvil_height=self.anvil_height,
            label=self._label(),
        )

    def lateral_properties(self) -> HammerLateral:
        """Casing mass, rotary inertia and bending properties for the pile component."""
        return HammerModel(self.spec()).lateral()

    @property
    def model(self) -> HammerModel:
        """The physics object (after ``setup``)."""
        return self._model

    # ------------------------------------------------------------------ contract
    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        self._model = HammerModel(self.spec())
        self._publish_state()
        self.evaluate()

    def initialise(self) -> None:
        self._model.initialise(self.w_head)
        self._publish_state()
        self.evaluate()

    def max_step(self) -> float:
        return self._model.max_step()

    def evaluate(self) -> None:
        m = self._model
        m.evaluate(self.w_head)
        self.F_head = m.F_head
        self.Q_head_x = m.Q_x
        self.Q_head_y = m.Q_y
        self.contact_anvil_follower = m.contact_af
        self.v_ram = m.v_ram
        self.E_ram_kin = m.E_ram_kin
        self.E_kin = m.E_kin
        self.E_strain = m.E_strain
        self.E_pot = m.E_pot
        self.W_follower = m.W_follower

    def do_step(self, t: float, h: float) -> None:
        self._model.step(h, self.w_head, self.v_head)
        self._publish_state()

    def get_state(self) -> dict[str, Any]:
        """The model's state (small: no matrices) and the current port values."""
        ports = {n: getattr(self, n) for n, p in self.ports.items() if p.causality is not Causality.PARAMETER}
        return {"model": self._model.get_state(), "ports": ports}

    def set_state(self, state: dict[str, Any]) -> None:
        self._model.set_state(state["model"])
        for n, v in state["ports"].items():
            setattr(self, n, v)

    def _publish_state(self) -> None:
        m = self._model
        self.w_anvil = m.w_anvil
        self.d_ram_anvil = m.d_ram_anvil
        self.d_casing_anvil = m.d_casing_anvil
        self.contact_ram_anvil = m.contact_ra
        self.contact_casing_anvil = m.contact_sh
        self.first_blow = not m.blow_over
