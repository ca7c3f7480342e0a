"""Pile-sleeve contact: non-tension springs between the pile nodes in a sleeve and the sleeve.

Thesis 3.6 (eq. 3.70-3.71) and Appendix C.6 (eq. C.55-C.58), generalised; derivation and
decisions in ``docs/contact.md``.

Kinematics
    The pile's lateral displacement over the sleeve is the Lagrange polynomial through the
    ``n >= 2`` pile nodes inside it (C.55 with four nodes for 0.5 m elements; here whatever
    nodes fall inside), ``u_p(d) = sum_i N_i(d) u_i`` with ``d`` the depth below the sleeve
    reference point.  A sleeve point at depth ``d`` moves by ``(u_x + rot_y d, u_y - rot_x d)``.

Segments (C.57)
    The sleeve is cut at the midpoints between nodes: segment ``s`` is node ``s``'s tributary
    cell clipped to the sleeve, so with four nodes on 0.5 m spacing the cells are 0.25, 0.5,
    0.5, 0.25 m as in C.57.  The segment's relative displacement is its mean
    ``r_s = (1/L_s) int_s (u_p - u_sleeve) dd = B_s . u - (u_sleeve + rot d_s)``, with
    ``B_si`` the segment mean of ``N_i`` (Gauss-Legendre, exact for the polynomial degree)
    and ``d_s`` the segment centroid.

Stiffness
    ``K`` is the TOTAL stiffness of the interface (N/m): a uniform relative displacement
    ``delta`` over the whole sleeve gives the total force ``K delta``.  Eq. 3.70 is a
    distributed load, so its stiffness is ``K' = K / H`` per metre of sleeve height ``H``,
    and segment ``s`` is a spring of stiffness ``k_s = K' L_s = K L_s / H``.

Laws (each segment a non-tension spring; energy ``1/2 k_s p_s^2``)
    * ``radial``: penetration ``p_s = max(|r_s| - g, 0)`` with clearance ``g >= 0``; the
      force on the pile is ``-k_s p_s r_s/|r_s|`` (along the radial direction, both planes).
      With ``g = 0`` it is the linear spring ``-k_s r_s`` in both planes.
    * ``one_sided`` (the thesis's eq. 3.70 / C.57): the pile touches one wall, of outward
      normal ``n = (cos a, sin a)``: ``p_s = max(n . r_s - g, 0)``, force ``-k_s p_s n``.
      With ``a = 0, g = 0`` this is eq. 3.70 exactly: one plane (x), compression only,
      switched per segment on the sign of the segment's integrated relative displacement.
    The force is continuous in the displacements (it vanishes where the spring opens).
    Optional vertical friction (regularised Coulomb): ``f_z,s = -mu |f_s| tanh(v_rel,s/v_reg)``
    with ``v_rel,s`` the segment mean of the pile's axial velocity minus the sleeve's.

Forces
    On the pile nodes the transpose of the interpolation, ``q_i = sum_s B_si f_s``, so the
    work of the nodal forces equals the work of the segment forces.  On the sleeve, force
    and moment about the reference point are exactly minus those on the pile, with the nodal
    forces acting at their nodes ``(0, 0, d_i)``: ``F = -sum q_i``,
    ``M = -sum (0, 0, d_i) x q_i = (sum d_i q_y,i, -sum d_i q_x,i, 0)``.  Since the
    interpolation reproduces linear fields (``sum_i B_si d_i = d_s``), this moment is also
    the one the springs' energy gives, so momentum, angular momentum and work all balance.
    Friction acts on the pile axis, so it carries no moment about the reference point.

Packed form (the step loop's)
    On ``y = [u_x, u_y, w, u_s, rot_s]`` (pile nodes' lateral and axial displacements, the
    sleeve's displacement and rotation) the segment relative displacements are one product
    ``r = R y`` and all forces ``p = [q_x, q_y, q_z, F, M] = G f`` one more, with ``G`` the
    rows above (``R^T`` to round-off: partition of unity and linear reproduction), so a
    law evaluation is a dozen array calls on preallocated buffers
    (:meth:`ContactLaw.evaluate_packed`).  The step loop's form adds the trapezoidal works
    and an "inputs unchanged" check on one packed input and one state vector
    (:meth:`ContactLaw.evaluate_state`); :func:`structural.kernels.contact_evaluate` is the
    same in one compiled call, on the structure of ``R`` and ``G`` rather than their
    products.
"""

from __future__ import annotations

import math
from typing import Literal

import attrs
import numpy as np

from .checks import SpecError, fail, finite, non_negative, positive

__all__ = ["ContactSpec", "ContactLaw", "ContactState", "ContactBuffers", "lagrange_basis", "segment_bounds", "MODES"]

MODES = ("radial", "one_sided")


def _mode_ok(instance: object, attribute: attrs.Attribute, value: object) -> None:
    if value not in MODES:
        raise fail(instance, attribute.name, value, f"one of {', '.join(map(repr, MODES))}")


@attrs.frozen
class ContactSpec:
    """Contact law parameters (SI)."""

    stiffness: float = attrs.field(default=2.1e9, validator=positive)  #: total K over the sleeve, N/m
    mode: Literal["radial", "one_sided"] = attrs.field(default="radial", validator=_mode_ok)
    clearance: float = attrs.field(default=0.0, validator=non_negative)  #: radial gap g, m
    azimuth_deg: float = attrs.field(default=0.0, validator=finite)  #: one_sided wall normal, from x to y
    friction: float = attrs.field(default=0.0, validator=non_negative)  #: Coulomb coefficient mu
    friction_velocity: float = attrs.field(default=1e-3, validator=positive)  #: regularisation v_reg, m/s


def lagrange_basis(nodes: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Values ``N[k, i] = N_i(x_k)`` of the Lagrange basis on ``nodes`` (eq. C.55)."""
    z = np.asarray(nodes, dtype=float)
    x = np.atleast_1d(np.asarray(x, dtype=float))
    n = z.size
    out = np.ones((x.size, n))
    for i in range(n):
        for j in range(n):
            if j != i:
                out[:, i] *= (x - z[j]) / (z[i] - z[j])
    return out


def segment_bounds(nodes: np.ndarray, top: float, bottom: float) -> np.ndarray:
    """Segment edges: the sleeve ends and the midpoints between consecutive nodes (eq. C.57)."""
    z = np.asarray(nodes, dtype=float)
    return np.concatenate([[top], 0.5 * (z[1:] + z[:-1]), [bottom]])


def _segment_means(nodes: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """``B[s, i]``: mean of ``N_i`` over segment ``s``, exact (Gauss-Legendre of enough points)."""
    n = len(nodes)
    xg, wg = np.polynomial.legendre.leggauss(n // 2 + 1)  # exact to degree n + 1 > n - 1
    a, b = edges[:-1], edges[1:]
    pts = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * xg[None, :]
    vals = lagrange_basis(nodes, pts.ravel()).reshape(len(a), len(xg), n)
    return 0.5 * np.einsum("g,sgi->si", wg, vals)


@attrs.frozen
class ContactState:
    """Everything the law gives for one set of displacements (forces in N, moments N.m, J)."""

    q_x: np.ndarray  #: force on each pile node along x
    q_y: np.ndarray
    q_z: np.ndarray  #: friction force on each pile node along z (down)
    F_sleeve: np.ndarray  #: (3,) force on the sleeve
    M_sleeve: np.ndarray  #: (3,) moment on the sleeve about its reference point
    active: np.ndarray  #: 1.0 where the segment spring is closed
    f_segment: np.ndarray  #: magnitude of each segment's normal force
    energy: float  #: energy stored in the springs


class ContactLaw:
    """The contact between the pile nodes at depths ``depths`` and a sleeve spanning ``[d_top, d_bottom]``.

    Depths are measured down from the sleeve reference point (m); ``depths`` are increasing,
    at least two of them, inside ``[d_top, d_bottom]``.
    """

    def __init__(self, spec: ContactSpec, depths: np.ndarray, d_top: float, d_bottom: float):
        d = np.asarray(depths, dtype=float)
        if d.ndim != 1 or d.size < 2:
            raise SpecError(
                f"ContactLaw: {d.size} pile node(s) inside the sleeve; the interpolation needs at least 2 "
                "(refine the pile grid dz to at most half the sleeve height)"
            )
        if np.any(np.diff(d) <= 0) or d[0] < d_top - 1e-9 or d[-1] > d_bottom + 1e-9:
            raise SpecError(f"ContactLaw: node depths {d.tolist()} must increase inside [{d_top:g}, {d_bottom:g}] m")
        self.spec = spec
        self.depths = d
        self.edges = segment_bounds(d, d_top, d_bottom)
        self.lengths = np.diff(self.edges)
        self.height = float(d_bottom - d_top)
        self.centroids = 0.5 * (self.edges[1:] + self.edges[:-1])
        self.B = _segment_means(d, self.edges)
        self.k_seg = spec.stiffness * self.lengths / self.height
        a = math.radians(spec.azimuth_deg)
        self.normal = (math.cos(a), math.sin(a))
        self.radial = spec.mode == "radial"
        # the packed form (module notes): r = R y, p = G f on y = [u_x, u_y, w, u_s, rot_s]
        n, S = d.size, self.lengths.size
        c, ones, Bd = self.centroids, self.B.sum(axis=1), self.B @ d
        R = np.zeros((2 * S, 3 * n + 6))
        R[:S, :n] = self.B
        R[S:, n:2 * n] = self.B
        R[:S, 3 * n] = -1.0
        R[S:, 3 * n + 1] = -1.0
        R[:S, 3 * n + 4] = -c
        R[S:, 3 * n + 3] = c
        G = np.zeros((3 * n + 6, 2 * S))
        G[:n, :S] = self.B.T
        G[n:2 * n, S:] = self.B.T
        G[3 * n, :S] = -ones
        G[3 * n + 1, S:] = -ones
        G[3 * n + 3, S:] = Bd
        G[3 * n + 4, :S] = -Bd
        self.R, self.G = R, G
        self._neg_k = -self.k_seg

    @property
    def n_segments(self) -> int:
        return int(self.lengths.size)

    def relative(self, u_x: np.ndarray, u_y: np.ndarray, u_s: np.ndarray, rot_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment-mean relative displacement (pile minus sleeve) along x and y."""
        c = self.centroids
        r_x = self.B @ u_x - (u_s[0] + rot_s[1] * c)
        r_y = self.B @ u_y - (u_s[1] - rot_s[0] * c)
        return r_x, r_y

    def buffers(self) -> "ContactBuffers":
        """Work arrays for :meth:`evaluate_packed` (one set per state kept)."""
        return ContactBuffers(self.depths.size, self.n_segments)

    def evaluate_packed(self, y: np.ndarray, v_z: np.ndarray | None, v_s: np.ndarray | None,
                        buf: "ContactBuffers", r0: np.ndarray | None = None) -> float:
        """The law on the packed displacements ``y = [u_x, u_y, w, u_s, rot_s]`` (3n + 6),
        written into ``buf``: ``buf.p = [q_x, q_y, q_z, F_sleeve, M_sleeve]``, ``buf.f_n``
        (segment normal forces), ``buf.active``; returns the spring energy.  ``r0``: a
        relative displacement subtracted (the sleeve position at which the pile sits
        centred, ``R y_ref``).  The same law as :meth:`evaluate`, in a dozen array calls."""
        spec = self.spec
        r, f, pen, p = buf.r, buf.f, buf.pen, buf.p
        np.dot(self.R, y, out=r)
        if r0 is not None:
            r -= r0
        r_x, r_y = buf.r2
        g = spec.clearance
        if self.radial:
            np.hypot(r_x, r_y, out=buf.rho)
            if g == 0.0:  # a linear spring in both planes: scale = pen / rho = 1
                pen[...] = buf.rho
                np.multiply(buf.r2, self._neg_k, out=buf.f2)
            else:
                np.subtract(buf.rho, g, out=pen)
                np.maximum(pen, 0.0, out=pen)
                # pen / rho -> 1 as rho -> 0 when g = 0; the product with r stays continuous
                scale = buf.scale
                scale[...] = 0.0
                np.divide(pen, buf.rho, out=scale, where=buf.rho > 0.0)
                np.multiply(buf.r2, self._neg_k * scale, out=buf.f2)
        else:
            nx, ny = self.normal
            np.multiply(r_x, nx, out=pen)
            pen += ny * r_y
            pen -= g
            np.maximum(pen, 0.0, out=pen)
            kp = self._neg_k * pen
            np.multiply(kp, nx, out=buf.f2[0])
            np.multiply(kp, ny, out=buf.f2[1])
        np.multiply(self.k_seg, pen, out=buf.f_n)
        np.dot(self.G, f, out=p)
        n = self.depths.size
        if spec.friction > 0.0 and v_z is not None:
            v_rel = self.B @ v_z - (0.0 if v_s is None else v_s[2])
            f_z = -spec.friction * buf.f_n * np.tanh(v_rel / spec.friction_velocity)
            q_z = buf.q_z
            np.dot(self.B.T, f_z, out=q_z)
            p[3 * n + 2] = -q_z.sum()
        np.greater(pen, 0.0, out=buf.active)
        return 0.5 * float(buf.f_n @ pen)

    # ------------------------------------------------------------ the step loop's form
    def kernel_constants(self, r0: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``C`` and ``par`` of :func:`structural.kernels.contact_evaluate` for this law and
        the reference relative displacement ``r0`` (2S, or None)."""
        n, spec = self.depths.size, self.spec
        C = np.zeros((n + 6, n))
        C[:n] = self.B
        C[n] = self.k_seg
        C[n + 1] = self.centroids
        C[n + 2] = self.B.sum(axis=1)
        C[n + 3] = self.B @ self.depths
        if r0 is not None:
            C[n + 4], C[n + 5] = np.asarray(r0, float).reshape(2, n)
        par = np.array([float(self.radial), spec.clearance, *self.normal, spec.friction, spec.friction_velocity])
        return C, par

    def evaluate_state(self, x: np.ndarray, C: np.ndarray, par: np.ndarray, st: np.ndarray) -> int:
        """:func:`structural.kernels.contact_evaluate` on the numpy path (:meth:`evaluate_packed`
        writing into views of ``st``, and two dot products; ``C`` supplies ``r0``, ``par`` is
        implied by the law): the reference the compiled kernel is tested against, and the path
        without numba."""
        v = self._bound(st, C)
        s = v.s
        if s[6] != 0.0 and np.array_equal(x[:v.m], v.key):
            return 0
        v.x[...] = x
        s[0] = self.evaluate_packed(v.y, v.v_z, v.v_s, v.buf, v.r0)
        p, n3 = v.buf.p, v.n3
        s[1] = math.hypot(p[n3], p[n3 + 1])
        W_p, W_s = s[4], s[5]
        if s[7] != 0.0:
            dp, dy = v.buf.dp, v.buf.dy
            np.add(v.p_a, p, out=dp)
            np.subtract(v.y, v.y_a, out=dy)
            W_p += 0.5 * float(dp[:n3] @ dy[:n3])
            W_s += 0.5 * float(dp[n3:] @ dy[n3:])
        s[2], s[3], s[6] = W_p, W_s, 1.0
        return 1

    def step_state(self, x: np.ndarray, C: np.ndarray, par: np.ndarray, st: np.ndarray) -> int:
        """:func:`structural.kernels.contact_step` on the numpy path."""
        r = self.evaluate_state(x, C, par, st)
        v = self._bound(st, C)
        v.y_a[...] = v.y
        v.p_a[...] = v.buf.p
        s = v.s
        s[4], s[5], s[7] = s[2], s[3], 1.0
        return r

    def _bound(self, st: np.ndarray, C: np.ndarray) -> "_StateViews":
        v = getattr(self, "_views", None)
        if v is None or v.st is not st or v.C is not C:
            v = self._views = _StateViews(self, st, C)
        return v

    def evaluate(
        self,
        u_x: np.ndarray,
        u_y: np.ndarray,
        u_s: np.ndarray,
        rot_s: np.ndarray,
        v_z: np.ndarray | None = None,
        v_s: np.ndarray | None = None,
    ) -> ContactState:
        """Forces for pile node displacements ``u_x, u_y`` and sleeve motion ``u_s, rot_s`` (3,)."""
        n = self.depths.size
        y = np.concatenate([u_x, u_y, np.zeros(n), u_s, rot_s]).astype(float)
        buf = self.buffers()
        energy = self.evaluate_packed(y, v_z, v_s, buf)
        return ContactState(
            q_x=buf.q_x.copy(), q_y=buf.q_y.copy(), q_z=buf.q_z.copy(), F_sleeve=buf.F.copy(), M_sleeve=buf.M.copy(),
            active=buf.active.copy(), f_segment=buf.f_n.copy(), energy=energy,
        )


class ContactBuffers:
    """The arrays :meth:`ContactLaw.evaluate_packed` writes (``n`` nodes, ``S`` segments), and
    named views of them: ``p`` = [q_x, q_y, q_z (n each), F (3), M (3)]; ``y`` the packed
    displacements (for the caller: the work of ``p`` over ``y``)."""

    _BASES = ("y", "r", "f", "rho", "pen", "scale", "f_n", "active", "p", "dp", "dy")

    def __init__(self, n: int, S: int):
        self.n, self.S = n, S
        self.y = np.zeros(3 * n + 6)
        self.r = np.zeros(2 * S)
        self.f = np.zeros(2 * S)
        self.rho, self.pen, self.scale = np.zeros(S), np.zeros(S), np.zeros(S)
        self.f_n, self.active = np.zeros(S), np.zeros(S)
        self.p = np.zeros(3 * n + 6)
        self.dp, self.dy = np.zeros(3 * n + 6), np.zeros(3 * n + 6)
        self._views()

    def _views(self) -> None:
        n, S = self.n, self.S
        self.r2 = self.r.reshape(2, S)
        self.f2 = self.f.reshape(2, S)
        self.q_x, self.q_y, self.q_z = self.p[:n], self.p[n:2 * n], self.p[2 * n:3 * n]
        self.F, self.M = self.p[3 * n:3 * n + 3], self.p[3 * n + 3:]

    # copies (a component's get_state) keep the views views of their own copied arrays
    def __getstate__(self) -> dict:
        return {"n": self.n, "S": self.S, **{k: getattr(self, k) for k in self._BASES}}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._views()


class _StateViews:
    """Named views of a state vector of :func:`structural.kernels.contact_layout` for the
    numpy path, with a :class:`ContactBuffers` whose outputs are views of it (no copies)."""

    def __init__(self, law: ContactLaw, st: np.ndarray, C: np.ndarray):
        from .kernels import contact_layout

        n = law.depths.size
        N, L = 3 * n + 6, contact_layout(n)
        self.st, self.C, self.n3 = st, C, 3 * n
        self.m = L["x"].stop if law.spec.friction > 0.0 else N  # the inputs the law reads
        self.x, self.key = st[L["x"]], st[:self.m]
        self.y, self.v_z, self.v_s = st[:N], st[N:N + n], st[N + n:L["x"].stop]
        self.y_a, self.p_a, self.s = st[L["y_a"]], st[L["p_a"]], st[L["s"]]
        buf = self.buf = law.buffers()
        buf.p, buf.f_n, buf.active = st[L["p"]], st[L["f_n"]], st[L["active"]]
        buf._views()
        r0 = C[n + 4:n + 6].reshape(-1)
        self.r0 = r0.copy() if np.any(r0) else None
