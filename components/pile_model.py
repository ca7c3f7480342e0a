"""Follower + pile + soil as finite-difference rods and beams: the physics, without ports.

Thesis sections 3.1 (eq. 3.1-3.16), 3.3 (eq. 3.49-3.59), 3.4 (eq. 3.60-3.63) and
Appendix B; corrections from ``shared/reference/GUIDE.md``.

Grid
    Nodes ``z_n = n dz``, ``n = 0 .. N``, z down from the follower top (node 0).  The
    follower occupies ``0 <= z <= L_F`` and the pile ``L_F <= z <= L_F + L_P``; both lengths
    must be whole multiples of ``dz`` so the rigid joint (eq. 3.4-3.5, 3.12-3.15) sits on a
    node.  The mudline is at ``z_m = L_F + L_P - penetration``; it need not be on a node.

Axial (Rayleigh-Love rod, eq. 3.1-3.6, B.7-B.27)
    The thesis's dummy-node finite differences are, row for row, the energy form below
    scaled by the node's tributary length (checked in the tests), so the matrices are built
    from the energies, which makes them symmetric by construction:

    * kinetic ``T = 1/2 sum_n m_n wdot_n^2 + 1/2 sum_e rho nu^2 Ip_e (wdot_{e+1}-wdot_e)^2/dz``
      (eq. A.14; ``Ip`` is the polar moment, as A.14 has it; eq. 3.1 writes ``I``),
      with lumped ``m_n = sum_e rho A_e dz/2`` over the elements at node n;
    * strain ``U = 1/2 sum_e EA_e (w_{e+1}-w_e)^2/dz``;
    * shaft soil: spring/dashpot per metre (eq. 3.57-3.58) times the length of the node's cell
      ``[z_n - dz/2, z_n + dz/2]`` below the mudline; tip disk (eq. 3.59) on the last node;
    * loads: ``F_head`` on node 0 (positive down = compression), gravity along the axis
      ``(rho A - rho_w A [submerged]) g cos(inclination)`` per metre (buoyancy as reduced
      weight; eq. 3.1's ``rho A g``).

Lateral, each horizontal plane (Rayleigh beam, eq. 3.7-3.16)
    * bending ``U = 1/2 sum_{n=1}^{N-1} EI_n kappa_n^2 dz``, ``kappa_n`` the central second
      difference (B.4).  For free ends (eq. 3.11, 3.16) this equals the dummy-node scheme
      with ``M = 0`` and ``Q = 0``; ``EI_n`` at the joint node is the mean of the two sides;
    * rotary inertia ``1/2 sum_e rho I_e (udot_{e+1}-udot_e)^2/dz`` (eq. A.30);
    * added mass on the part in water (GUIDE item 5): ``C_a rho_w pi D^2/4`` outside plus
      ``f_int rho_w pi D_i^2/4`` of entrained internal water, per metre;
    * shaft soil springs/dashpots from Novak-Nogami-Aboul-Ella (eq. 3.49, 3.51-3.52);
    * hammer lateral inertia: the casing is a rigid body riding on the follower top, its
      centre of gravity ``e`` above node 0 and moving with ``u_0 - e theta_0``,
      ``theta_0 = (u_1 - u_0)/dz``; it adds ``m (a a^T)`` and ``J/dz^2 (g g^T)`` to the mass
      matrix.  The casing's own bending stiffness is not modelled (treated as rigid: the
      hammer is short and much stiffer than the follower it sits on);
    * loads: ``Q_head`` on node 0 (eq. 3.10), sleeve forces on the sleeve nodes, and with an
      inclination the lateral component of the (buoyant) weight, hammer weight included.
    Axial-lateral coupling (P-delta) is not modelled, as in the thesis.

Time integration
    Central differences with the dashpots at the mean of the two half-step velocities::

        (M + h/2 C) v_{n+1/2} = (M - h/2 C) v_{n-1/2} + h (f_n - K w_n),
        w_{n+1} = w_n + h v_{n+1/2}.

    ``M`` is not diagonal (rotary inertia), so ``M + h/2 C`` is factorised once per step size.
    The damping treatment is unconditionally stable, so the limit is the undamped one,
    ``h < 2/omega_max``, with ``omega_max`` from the actual ``K`` and ``M``
    (:meth:`PileModel.max_step`).  The scheme conserves exactly (to round-off) the
    discrete energy ``E_{n+1/2} = 1/2 v_{n+1/2}^T M v_{n+1/2} + 1/2 w_n^T K w_{n+1}``:

        E_{n+1/2} - E_{n-1/2} = f_n . (w_{n+1} - w_{n-1})/2 - h vbar^T C vbar,

    and the energy outputs are these discrete energies and works, so closure is testable.
    Start: ``w_0`` (static equilibrium or undeformed), at rest (``v_{-1/2} = 0``).  The
    velocity at ``t_n`` is the second-order explicit estimate ``(3 v_{n-1/2} - v_{n-3/2})/2``,
    so displacement and velocity are state outputs depending on no input.

Verification (tests/test_pile.py)
    Table 4.1 (pile alone, free top, no tip, Novak at 50 Hz, 40 m): the FDM agrees with the
    exact frequency equation to < 0.09 % (six modes) and with the thesis's FDM column to
    < 0.4 %.  At 50 m our FDM still matches the exact equation, but the thesis column is
    7.7 % / 2.1 % above both for modes 1 / 2; the exact equation reproduces that column
    only with a 17 % stiffer shaft, so the thesis used a different soil stiffness there.
    Lateral (Table 4.2 configuration): < 0.35 % against the exact transfer-matrix solution.
    A few lateral modes near the grid cut-off (> 1.9 kHz at dz = 0.5 m) live in the stiffer
    follower, are evanescent in the pile and so undamped to round-off; all others decay.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import attrs
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cosim.ports import finite, non_negative, positive

from .soil import SoilProfile

__all__ = [
    "TubeSection",
    "PileGeometry",
    "WaterSpec",
    "HammerInertia",
    "PileSpec",
    "PileModel",
    "sleeve_node_indices",
]

INCH = 0.0254
_DENSE_LIMIT = 700  # below this many nodes a dense inverse is faster than a sparse solve


@attrs.frozen
class TubeSection:
    """Circular hollow section: outer diameter and wall thickness (m)."""

    outer_diameter: float = attrs.field(validator=positive)
    wall_thickness: float = attrs.field(validator=positive)

    def __attrs_post_init__(self) -> None:
        if self.wall_thickness > self.outer_diameter / 2:
            raise ValueError(
                f"TubeSection: wall_thickness = {self.wall_thickness!r} m exceeds the outer radius "
                f"{self.outer_diameter / 2!r} m; expected 0 < t <= D/2"
            )

    @property
    def r_out(self) -> float:
        return self.outer_diameter / 2

    @property
    def r_in(self) -> float:
        return self.outer_diameter / 2 - self.wall_thickness

    @property
    def area(self) -> float:
        return math.pi * (self.r_out**2 - self.r_in**2)

    @property
    def I(self) -> float:  # noqa: E743 - second moment of area about a diameter
        return math.pi / 4 * (self.r_out**4 - self.r_in**4)

    @property
    def Ip(self) -> float:
        """Polar second moment of area (Rayleigh-Love lateral inertia, eq. A.13)."""
        return 2.0 * self.I


@attrs.frozen
class PileGeometry:
    """Follower on top of the pile, the penetration and the grid step ``dz`` (all m)."""

    pile_length: float = attrs.field(default=55.0, validator=positive)
    pile: TubeSection = TubeSection(36 * INCH, 1 * INCH)
    follower_length: float = attrs.field(default=8.0, validator=non_negative)
    follower: TubeSection = TubeSection(36 * INCH, 2 * INCH)
    penetration: float = attrs.field(default=40.0, validator=finite)
    dz: float = attrs.field(default=0.5, validator=positive)

    def __attrs_post_init__(self) -> None:
        if not (0.0 < self.penetration < self.pile_length):
            raise ValueError(
                f"PileGeometry: penetration = {self.penetration!r} m is invalid; expected "
                f"0 < penetration < pile_length = {self.pile_length!r} m"
            )
        for name, length in (("pile_length", self.pile_length), ("follower_length", self.follower_length)):
            n = length / self.dz
            if abs(n - round(n)) > 1e-9 * max(1.0, n):
                raise ValueError(
                    f"PileGeometry: {name} = {length!r} m is not a whole number of dz = {self.dz!r} m "
                    f"({n:.6g} cells); the follower/pile joint must sit on a node: choose dz dividing both lengths"
                )

    @property
    def n_follower(self) -> int:
        return round(self.follower_length / self.dz)

    @property
    def n_elements(self) -> int:
        return self.n_follower + round(self.pile_length / self.dz)

    @property
    def total_length(self) -> float:
        return self.follower_length + self.pile_length

    @property
    def z_mudline(self) -> float:
        return self.total_length - self.penetration

    @property
    def z_nodes(self) -> np.ndarray:
        return np.arange(self.n_elements + 1) * self.dz


@attrs.frozen
class WaterSpec:
    """Still water around the pile above the mudline (GUIDE item 5)."""

    depth: float = attrs.field(default=136.0, validator=non_negative)
    rho: float = attrs.field(default=1025.0, validator=non_negative)
    C_a: float = attrs.field(default=1.0, validator=non_negative)
    internal_factor: float = attrs.field(default=1.0, validator=non_negative)
    buoyancy: bool = True


@attrs.frozen
class HammerInertia:
    """Rigid hammer casing on the follower top, for the lateral motion only."""

    mass: float = attrs.field(default=0.0, validator=non_negative)
    inertia: float = attrs.field(default=0.0, validator=non_negative)  # about its CoG, horizontal axis
    cog_height: float = attrs.field(default=0.0, validator=finite)  # CoG above the follower top (< 0: below)


@attrs.frozen
class PileSpec:
    """Everything :class:`PileModel` needs."""

    geometry: PileGeometry = PileGeometry()
    soil: SoilProfile = SoilProfile()
    water: WaterSpec = WaterSpec()
    hammer: HammerInertia = HammerInertia()
    E: float = attrs.field(default=2.1e11, validator=positive)
    rho: float = attrs.field(default=7800.0, validator=positive)
    nu: float = attrs.field(default=0.29, validator=non_negative)
    g: float = attrs.field(default=9.81, validator=non_negative)
    inclination_deg: float = attrs.field(default=0.0, validator=finite)
    azimuth_deg: float = attrs.field(default=0.0, validator=finite)
    rotary_inertia: bool = True
    shaft_damping: bool = True
    tip: bool = True
    tip_plugged: bool = False
    sleeve_height: float = attrs.field(default=1.5, validator=positive)
    sleeve_top_above_mudline: float = attrs.field(default=3.0, validator=finite)
    gauge_depths: tuple[float, ...] = attrs.field(default=(1.0, 10.0, 20.0), converter=lambda v: tuple(float(x) for x in np.ravel(v)))

    def __attrs_post_init__(self) -> None:
        if not (0.0 <= self.inclination_deg < 90.0):
            raise ValueError(f"PileSpec: inclination_deg = {self.inclination_deg!r} is invalid; expected 0 <= value < 90")
        for d in self.gauge_depths:
            if not (0.0 <= d < self.geometry.pile_length):
                raise ValueError(
                    f"PileSpec: gauge depth {d!r} m is invalid; expected 0 <= depth < pile_length = "
                    f"{self.geometry.pile_length!r} m (measured down from the pile head)"
                )
        sleeve_node_indices(self)  # raises if the sleeve holds no node


def sleeve_node_indices(spec: PileSpec) -> np.ndarray:
    """Indices of the nodes inside the sleeve (top ``sleeve_top_above_mudline`` above the mudline)."""
    geo = spec.geometry
    z = geo.z_nodes
    top = geo.z_mudline - spec.sleeve_top_above_mudline
    bottom = top + spec.sleeve_height
    tol = 1e-9 * geo.dz
    idx = np.nonzero((z >= top - tol) & (z <= bottom + tol))[0]
    if idx.size == 0:
        raise ValueError(
            f"PileSpec: the sleeve z in [{top:g}, {bottom:g}] m holds no pile node (nodes 0 .. {z[-1]:g} m, "
            f"dz = {geo.dz:g} m); check penetration, sleeve_top_above_mudline and sleeve_height"
        )
    return idx


def _overlap(lo: np.ndarray, hi: np.ndarray, a: float, b: float) -> np.ndarray:
    return np.clip(np.minimum(hi, b) - np.maximum(lo, a), 0.0, None)


def _diff_operator(n_nodes: int) -> sp.csr_matrix:
    """(N x N+1) first difference: row e gives x_{e+1} - x_e."""
    n_el = n_nodes - 1
    return sp.diags([-np.ones(n_el), np.ones(n_el)], [0, 1], shape=(n_el, n_nodes), format="csr")


class _Stepper:
    """``x -> (M + h/2 C)^{-1} x`` for one step size: dense inverse when small, else sparse LU."""

    def __init__(self, M: sp.spmatrix, c_diag: np.ndarray, h: float):
        A = (M + sp.diags(0.5 * h * c_diag)).tocsc()
        self.h = h
        if A.shape[0] <= _DENSE_LIMIT:
            self._inv = sla.inv(A.toarray())
            self.solve: Callable[[np.ndarray], np.ndarray] = self._inv.__matmul__
        else:
            self._lu = spla.splu(A)
            self.solve = self._lu.solve


class PileModel:
    """State and stepping of the follower + pile + soil.

    Axial state: ``w`` (N+1,), ``v_half`` = v_{n-1/2}.  Lateral state: ``u`` (N+1, 2) for the
    x and y planes (same matrices), ``du_half``.  :meth:`step` advances by ``h`` with loads at
    ``t_n``; energies and works are accumulated as documented in the module docstring.
    """

    def __init__(self, spec: PileSpec):
        self.spec = spec
        geo = spec.geometry
        self.dz = dz = geo.dz
        self.z = geo.z_nodes
        n = self.n_nodes = geo.n_elements + 1
        n_el = n - 1
        self.i_pile_head = geo.n_follower
        idx = sleeve_node_indices(spec)
        self.sleeve_index = idx
        # consecutive by construction: a slice indexes faster than an index array
        self.sleeve_nodes = slice(int(idx[0]), int(idx[-1]) + 1)
        sec = [geo.follower] * geo.n_follower + [geo.pile] * (n_el - geo.n_follower)
        A_e = np.array([s.area for s in sec])
        I_e = np.array([s.I for s in sec])
        Ip_e = np.array([s.Ip for s in sec])
        ro_e = np.array([s.r_out for s in sec])
        ri_e = np.array([s.r_in for s in sec])
        self.EA_e = spec.E * A_e
        rho, E = spec.rho, spec.E

        # tributary cells of the nodes and the parts of them in soil / in water
        lo = np.maximum(self.z - dz / 2, 0.0)
        hi = np.minimum(self.z + dz / 2, geo.total_length)
        self.cell = hi - lo
        z_m = geo.z_mudline
        self.in_soil = _overlap(lo, hi, z_m, geo.total_length)
        z_surface = z_m - spec.water.depth
        self.in_water = _overlap(lo, hi, z_surface, z_m)

        def lump(per_el: np.ndarray) -> np.ndarray:
            out = np.zeros(n)
            out[:-1] += per_el * dz / 2
            out[1:] += per_el * dz / 2
            return out

        def lump_part(per_el: np.ndarray, a: float, b: float) -> np.ndarray:
            # per-element density integrated over each node's half-cells that lie in [a, b]
            out = np.zeros(n)
            z0, z1 = self.z[:-1], self.z[1:]
            mid = 0.5 * (z0 + z1)
            out[:-1] += per_el * _overlap(z0, mid, a, b)
            out[1:] += per_el * _overlap(mid, z1, a, b)
            return out

        D = _diff_operator(n)
        self._D = D
        m_ax = lump(rho * A_e)
        self.steel_mass = m_ax
        rl = spec.nu**2 if spec.rotary_inertia else 0.0
        M_ax = sp.diags(m_ax) + D.T @ sp.diags(rho * rl * Ip_e / dz) @ D
        K_ax = D.T @ sp.diags(self.EA_e / dz) @ D

        # soil: shaft per metre at the pile's outer radius; tip on the last node
        r0 = geo.pile.r_out
        k_v, c_v = spec.soil.vertical(r0)
        k_l, c_l = spec.soil.lateral(r0)
        if not spec.shaft_damping:
            c_v = c_l = 0.0
        self.shaft = {"k_vertical": k_v, "c_vertical": c_v, "k_lateral": k_l, "c_lateral": c_l}
        k_ax_diag = k_v * self.in_soil
        c_ax_diag = c_v * self.in_soil
        r_tip = geo.pile.r_out if spec.tip_plugged else math.sqrt(geo.pile.r_out**2 - geo.pile.r_in**2)
        self.tip = (0.0, 0.0)
        if spec.tip:
            k_t, c_t = spec.soil.tip(r_tip)
            if not spec.shaft_damping:
                c_t = 0.0
            self.tip = (k_t, c_t)
            k_ax_diag[-1] += k_t
            c_ax_diag[-1] += c_t
        self.K_ax_structure = K_ax.tocsr()
        self.K_ax = (K_ax + sp.diags(k_ax_diag)).tocsr()
        self.M_ax = M_ax.tocsr()
        self.c_ax = c_ax_diag

        # lateral
        water = spec.water
        m_water_e = water.rho * math.pi * (water.C_a * ro_e**2 + water.internal_factor * ri_e**2)
        self.added_mass = lump_part(m_water_e, z_surface, z_m)
        m_lat = m_ax + self.added_mass
        ri = 1.0 if spec.rotary_inertia else 0.0
        M_lat = sp.diags(m_lat) + D.T @ sp.diags(rho * ri * I_e / dz) @ D
        ham = spec.hammer
        if ham.mass > 0 or ham.inertia > 0:
            a = np.zeros(n)
            e = ham.cog_height
            a[0], a[1] = 1.0 + e / dz, -e / dz
            gvec = np.zeros(n)
            gvec[0], gvec[1] = -1.0 / dz, 1.0 / dz
            block = ham.mass * np.outer(a[:2], a[:2]) + ham.inertia * np.outer(gvec[:2], gvec[:2])
            M_lat = M_lat + sp.csr_matrix((block.ravel(), ([0, 0, 1, 1], [0, 1, 0, 1])), shape=(n, n))
            self._hammer_a = a
        else:
            self._hammer_a = None
        EI_e = E * I_e
        EI_n = 0.5 * (EI_e[:-1] + EI_e[1:])  # interior nodes 1..N-1
        D2 = sp.diags([np.ones(n - 2), -2 * np.ones(n - 2), np.ones(n - 2)], [0, 1, 2], shape=(n - 2, n)) / dz**2
        K_lat = D2.T @ sp.diags(EI_n * dz) @ D2
        self.K_lat_structure = K_lat.tocsr()
        self.K_lat = (K_lat + sp.diags(k_l * self.in_soil)).tocsr()
        self.M_lat = M_lat.tocsr()
        self.c_lat = c_l * self.in_soil

        # gravity (buoyant weight) along and across the axis
        inc = math.radians(spec.inclination_deg)
        az = math.radians(spec.azimuth_deg)
        buoy = water.rho * lump_part(A_e, z_surface, z_m) if water.buoyancy else 0.0
        weight = (m_ax - buoy) * spec.g
        self.f_grav_ax = weight * math.cos(inc)
        lat = weight * math.sin(inc)
        f_lat = np.zeros((n, 2))
        f_lat[:, 0] = lat * math.cos(az)
        f_lat[:, 1] = lat * math.sin(az)
        if self._hammer_a is not None and ham.mass > 0:
            w_h = ham.mass * spec.g * math.sin(inc)
            f_lat[:, 0] += w_h * math.cos(az) * self._hammer_a
            f_lat[:, 1] += w_h * math.sin(az) * self._hammer_a
        self.f_grav_lat = f_lat

        self.axial_supported = bool(np.any(k_ax_diag > 0))
        self.lateral_supported = bool(k_l > 0 and np.count_nonzero(self.in_soil) >= 2)
        self._steppers: dict[float, tuple[_Stepper, _Stepper]] = {}
        self._max_step: float | None = None
        self.reset()

    # ------------------------------------------------------------------ matrices
    def axial_matrices(self) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """``(M, C, K)`` of the axial motion, exactly those the stepper uses."""
        return self.M_ax, sp.diags(self.c_ax).tocsr(), self.K_ax

    def lateral_matrices(self) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """``(M, C, K)`` of the lateral motion in one plane (x and y are identical)."""
        return self.M_lat, sp.diags(self.c_lat).tocsr(), self.K_lat

    def max_step(self) -> float:
        """Stability limit ``2 / omega_max`` of the undamped central-difference scheme."""
        if self._max_step is None:
            lam = 0.0
            for M, K in ((self.M_ax, self.K_ax), (self.M_lat, self.K_lat)):
                if M.shape[0] <= 1500:
                    top = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True, subset_by_index=[M.shape[0] - 1] * 2)[0]
                else:
                    top = spla.eigsh(K.tocsc(), k=1, M=M.tocsc(), which="LA", return_eigenvectors=False, tol=1e-8)[0]
                lam = max(lam, float(top))
            self._max_step = 2.0 / math.sqrt(lam)
        return self._max_step

    # ------------------------------------------------------------------ state
    def reset(self, w0: np.ndarray | None = None, u0: np.ndarray | None = None) -> None:
        """Place the pile at ``w0``, ``u0`` (default undeformed), at rest; zero the works."""
        n = self.n_nodes
        self.w = np.zeros(n) if w0 is None else np.array(w0, float)
        self.w_prev = self.w.copy()
        self.v_half = np.zeros(n)
        self.v_half_prev = np.zeros(n)
        self.u = np.zeros((n, 2)) if u0 is None else np.array(u0, float)
        self.u_prev = self.u.copy()
        self.du_half = np.zeros((n, 2))
        self.du_half_prev = np.zeros((n, 2))
        self.Kw = self.K_ax @ self.w
        self.Ku = self.K_lat @ self.u
        self.t_steps = 0
        self.W_F_head = 0.0
        self.W_ext_ax = 0.0
        self.W_damp_ax = 0.0
        self.W_Q_head = 0.0
        self.W_sleeve = 0.0
        self.W_ext_lat = 0.0
        self.W_damp_lat = 0.0
        self.E_kin_ax = 0.0
        self.E_strain_ax = 0.5 * float(self.w @ self.Kw)
        self.E_kin_lat = 0.0
        self.E_strain_lat = 0.5 * float(np.sum(self.u * self.Ku))

    def loads(self, F_head: float, Q_x: float, Q_y: float, q_x: np.ndarray, q_y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """External nodal loads (axial (N+1,), lateral (N+1, 2)) for given inputs."""
        f = self.f_grav_ax.copy()
        f[0] += F_head
        fl = self.f_grav_lat.copy()
        fl[0, 0] += Q_x
        fl[0, 1] += Q_y
        fl[self.sleeve_nodes, 0] += q_x
        fl[self.sleeve_nodes, 1] += q_y
        return f, fl

    def static_equilibrium(self, F_head: float, Q_x: float, Q_y: float, q_x: np.ndarray, q_y: np.ndarray) -> None:
        """Settle into static equilibrium ``K w = f`` under the given inputs, at rest.

        A direction without soil support (``G = 0`` or no soil nodes) has a singular
        ``K``; it starts undeformed instead (its loads then act dynamically from t0).
        """
        f, fl = self.loads(F_head, Q_x, Q_y, q_x, q_y)
        w0 = spla.spsolve(self.K_ax.tocsc(), f) if self.axial_supported else None
        u0 = None
        if self.lateral_supported:
            lu = spla.splu(self.K_lat.tocsc())
            u0 = np.column_stack([lu.solve(fl[:, 0]), lu.solve(fl[:, 1])])
        self.reset(w0, u0)

    def _stepper(self, h: float) -> tuple[_Stepper, _Stepper]:
        st = self._steppers.get(h)
        if st is None:
            st = (_Stepper(self.M_ax, self.c_ax, h), _Stepper(self.M_lat, self.c_lat, h))
            self._steppers = {h: st}  # one step size at a time
        return st

    def step(self, h: float, F_head: float, Q_x: float, Q_y: float, q_x: np.ndarray, q_y: np.ndarray) -> None:
        """Advance from t_n to t_n + h with the inputs held at their t_n values."""
        s_ax, s_lat = self._stepper(h)
        sn = self.sleeve_nodes
        # ---- axial
        f = self.f_grav_ax.copy()
        f[0] += F_head
        c = self.c_ax
        v_old = self.v_half
        v_new = v_old + h * s_ax.solve(f - self.Kw - c * v_old)
        w_new = self.w + h * v_new
        Kw_new = self.K_ax @ w_new
        vbar = 0.5 * (v_new + v_old)
        dw2 = 0.5 * (w_new - self.w_prev)
        self.W_ext_ax += float(f @ dw2)
        self.W_F_head += F_head * dw2[0]
        self.W_damp_ax += h * float(vbar @ (c * vbar))
        self.E_kin_ax = 0.5 * float(v_new @ (self.M_ax @ v_new))
        self.E_strain_ax = 0.5 * float(self.w @ Kw_new)
        self.w_prev, self.w, self.Kw = self.w, w_new, Kw_new
        self.v_half_prev, self.v_half = v_old, v_new
        # ---- lateral, both planes at once
        fl = self.f_grav_lat.copy()
        fl[0, 0] += Q_x
        fl[0, 1] += Q_y
        fl[sn, 0] += q_x
        fl[sn, 1] += q_y
        cl = self.c_lat[:, None]
        du_old = self.du_half
        du_new = du_old + h * s_lat.solve(fl - self.Ku - cl * du_old)
        u_new = self.u + h * du_new
        Ku_new = self.K_lat @ u_new
        dubar = 0.5 * (du_new + du_old)
        du2 = 0.5 * (u_new - self.u_prev)
        self.W_ext_lat += float(np.vdot(fl, du2))
        self.W_Q_head += Q_x * du2[0, 0] + Q_y * du2[0, 1]
        self.W_sleeve += float(q_x @ du2[sn, 0] + q_y @ du2[sn, 1])
        self.W_damp_lat += h * float(np.vdot(dubar, cl * dubar))
        self.E_kin_lat = 0.5 * float(np.vdot(du_new, self.M_lat @ du_new))
        self.E_strain_lat = 0.5 * float(np.vdot(self.u, Ku_new))
        self.u_prev, self.u, self.Ku = self.u, u_new, Ku_new
        self.du_half_prev, self.du_half = du_old, du_new
        self.t_steps += 1

    # ------------------------------------------------------------------ derived outputs
    # The component publishes exactly these, so an assembled hammer + pile component that
    # calls them gets bit-identical coupling values.
    def velocity(self) -> np.ndarray:
        """Axial velocity estimate at the current time, ``(3 v_{n-1/2} - v_{n-3/2})/2``."""
        return 1.5 * self.v_half - 0.5 * self.v_half_prev

    def lateral_velocity(self) -> np.ndarray:
        return 1.5 * self.du_half - 0.5 * self.du_half_prev

    def head_velocity(self) -> float:
        """Axial velocity of the follower top (node 0) at the current time."""
        return float(1.5 * self.v_half[0] - 0.5 * self.v_half_prev[0])

    def sleeve_displacement(self) -> np.ndarray:
        """Lateral displacement (n_sleeve, 2) of the sleeve nodes."""
        return self.u[self.sleeve_nodes]

    def sleeve_velocity(self) -> np.ndarray:
        """Lateral velocity estimate (n_sleeve, 2) of the sleeve nodes."""
        sn = self.sleeve_nodes
        return 1.5 * self.du_half[sn] - 0.5 * self.du_half_prev[sn]

    def normal_force(self, element: np.ndarray | int) -> np.ndarray:
        """Compressive-positive normal force ``-EA dw/dz`` in the given elements (strain-gauge force)."""
        e = np.asarray(element)
        return -self.EA_e[e] * (self.w[e + 1] - self.w[e]) / self.dz

    def strain_energy_density(self) -> np.ndarray:
        """Axial strain energy per metre of each element, ``EA/2 (dw/dz)^2`` (J/m, Fig. 4.4)."""
        eps = np.diff(self.w) / self.dz
        return 0.5 * self.EA_e * eps * eps

    def head_normal_force(self) -> float:
        """Normal force in the first pile element below the follower joint (compression positive)."""
        e = min(self.i_pile_head, self.n_nodes - 2)
        return float(-self.EA_e[e] * (self.w[e + 1] - self.w[e]) / self.dz)

    def gauge_elements(self) -> np.ndarray:
        d = np.asarray(self.spec.gauge_depths, float)
        e = self.i_pile_head + np.floor(d / self.dz + 1e-9).astype(int)
        return np.minimum(e, self.n_nodes - 2)

    def state(self) -> dict[str, Any]:
        keys = ("w", "w_prev", "v_half", "v_half_prev", "u", "u_prev", "du_half", "du_half_prev", "Kw", "Ku",
                "t_steps", "W_F_head", "W_ext_ax", "W_damp_ax", "W_Q_head", "W_sleeve", "W_ext_lat",
                "W_damp_lat", "E_kin_ax", "E_strain_ax", "E_kin_lat", "E_strain_lat")
        return {k: (getattr(self, k).copy() if isinstance(getattr(self, k), np.ndarray) else getattr(self, k)) for k in keys}

    def set_state(self, state: dict[str, Any]) -> None:
        for k, v in state.items():
            setattr(self, k, v.copy() if isinstance(v, np.ndarray) else v)
