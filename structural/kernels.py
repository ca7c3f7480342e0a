"""Compiled kernels of the central-difference step on banded matrices (optional numba).

The structural models spend most of a step in Python and numpy dispatch, not arithmetic: a
pile step is under 2 us of floating-point work spread over some thirty numpy calls.  The
kernels here do one whole step of :class:`structural.integrators.CentralDifference` for a
banded ``K`` and a banded ``M + h/2 C`` (its Cholesky factor) in one pass, energies and
works included at no measurable cost.  They are plain Python loops: compiled by numba
(``cache=True``, so only the first run on a machine pays the few seconds of compilation)
when it is installed, and run as they are otherwise (the integrator then keeps its numpy
path, which the tests compare the kernels against to 1e-12).  ``NUMBA`` says which.

Band storage: ``band[d, i] = A[i, i + d - p]`` for a half-bandwidth ``p`` (zero outside
the matrix); the Cholesky factor ``L`` of an SPD band matrix is scipy's lower form
``chol[k, j] = L[j + k, j]`` (:func:`scipy.linalg.cholesky_banded`).
"""

from __future__ import annotations

import os

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

__all__ = ["NUMBA", "P", "band", "half_bandwidth", "cholesky_band", "band_matvec", "pack", "cd_step", "cd_step_any", "pile_step", "pile_outputs", "band_solve", "cd_kick", "hammer_monitor", "hammer_contacts", "hammer_staggered", "hammer_step", "hammer_flags", "hammer_outputs", "hammer_macro", "hammer_reeval", "HAMMER_BK", "HAMMER_SC", "cd_step_diag", "modal_step", "dot", "compiled"]

try:  # pragma: no cover - depends on the environment
    if os.environ.get("PILECOSIM_NO_NUMBA"):
        raise ImportError("disabled by PILECOSIM_NO_NUMBA")
    import numba

    NUMBA = True
    _jit = numba.njit(cache=True, nogil=True)
except ImportError:  # pragma: no cover
    NUMBA = False

    def _jit(f):  # type: ignore[no-redef]
        return f


def half_bandwidth(A) -> int:
    """Largest ``|i - j|`` of a nonzero entry."""
    C = sp.coo_matrix(A)
    nz = C.data != 0
    return int(np.max(np.abs(C.row[nz] - C.col[nz]))) if np.any(nz) else 0


#: every band is stored with this half-bandwidth (zero-padded): a fixed five-term row makes
#: the compiled loops several times faster than a loop over a variable band
P = 2


def band(A, p: int = P) -> np.ndarray:
    """``(2p + 1, n)`` band storage of ``A`` (module notes); entries beyond ``p`` must be zero."""
    D = A.toarray() if sp.issparse(A) else np.asarray(A, float)
    n = D.shape[0]
    if half_bandwidth(D) > p:
        raise ValueError(f"band: half-bandwidth {half_bandwidth(D)} > {p}")
    out = np.zeros((2 * p + 1, n))
    for d in range(-p, p + 1):
        i = np.arange(max(0, -d), min(n, n - d))
        out[d + p, i] = D[i, i + d]
    return out


def cholesky_band(A, q: int = P) -> tuple[np.ndarray, np.ndarray]:
    """Lower Cholesky factor ``(q + 1, n)`` of the SPD band matrix ``A`` (zero-padded to ``q``
    sub-diagonals) and the reciprocals of its diagonal."""
    D = A.toarray() if sp.issparse(A) else np.asarray(A, float)
    n = D.shape[0]
    qa = max(half_bandwidth(D), 1)
    if qa > q:
        raise ValueError(f"cholesky_band: half-bandwidth {qa} > {q}")
    ab = np.zeros((qa + 1, n))
    for k in range(qa + 1):
        ab[k, : n - k] = np.diagonal(D, -k)
    L = np.zeros((q + 1, n))
    L[: qa + 1] = sla.cholesky_banded(ab, lower=True)
    return L, 1.0 / L[0]


@_jit
def _band_row(B, x, i, j, n, m):
    s = 0.0
    for d in range(5):
        r = i + d - 2
        if 0 <= r < n:
            s += B[d, i] * x[r * m + j]
    return s


@_jit
def band_matvec(B, x, out):
    """``out = A x`` for ``A`` in band storage ``B`` (half-bandwidth 2); ``x``, ``out`` flat
    (n m,) views of (n, m) C-ordered blocks, one product per column."""
    n = B.shape[1]
    m = x.shape[0] // n
    b0, b1, b2, b3, b4 = B[0], B[1], B[2], B[3], B[4]
    for j in range(m):
        for i in range(min(2, n)):
            out[i * m + j] = _band_row(B, x, i, j, n, m)
        for i in range(2, n - 2):
            k = i * m + j
            out[k] = (b0[i] * x[k - 2 * m] + b1[i] * x[k - m] + b2[i] * x[k]
                      + b3[i] * x[k + m] + b4[i] * x[k + 2 * m])
        for i in range(max(2, n - 2), n):
            out[i * m + j] = _band_row(B, x, i, j, n, m)


def pack(Kb: np.ndarray, L: np.ndarray, dinv: np.ndarray, c: np.ndarray, Mb: np.ndarray) -> np.ndarray:
    """The constants of one step size as one ``(15, n)`` array (one kernel argument, not five):
    rows 0-4 ``K`` band, 5-7 Cholesky factor of ``M + h/2 C``, 8 its reciprocal diagonal,
    9 dashpots (zero: undamped), 10-14 ``M`` band."""
    return np.ascontiguousarray(np.vstack([Kb, L, dinv[None], c[None], Mb]))


@_jit
def cd_step(h, f, w, w_prev, v, C, energies, w_new, v_new, Kw_new, dw, tmp):
    """One central-difference step; states flat (n m,) views of (n, m) C-ordered blocks;
    ``C`` from :func:`pack`; ``tmp`` scratch of the states' size.

    ``r = f - K w - C v``; ``a = (M + h/2 C)^-1 r`` by the band Cholesky factor ``L``;
    ``v_new = v + h a``; ``w_new = w + h v_new``; ``Kw_new = K w_new``.  With ``energies``:
    ``dw = (w_new - w_prev)/2`` and the return value ``(E_kin, E_strain, dW_ext, dW_damp)``
    of the module docstring of :mod:`structural.integrators` (zeros otherwise).
    """
    n = C.shape[1]
    m = w.shape[0] // n
    Kb = C[0:5]
    c = C[9]
    Mb = C[10:15]
    r = v_new  # the right-hand side, solved in place
    band_matvec(Kb, w, r)
    for j in range(m):
        for i in range(n):
            k = i * m + j
            r[k] = f[k] - r[k] - c[i] * v[k]
    band_solve(C, r, r)
    for k in range(n * m):
        vn = v[k] + h * r[k]
        v_new[k] = vn
        w_new[k] = w[k] + h * vn
    band_matvec(Kb, w_new, Kw_new)
    if not energies:
        return 0.0, 0.0, 0.0, 0.0
    e_strain = 0.0
    w_ext = 0.0
    w_damp = 0.0
    for i in range(n):
        for j in range(m):
            k = i * m + j
            e_strain += w[k] * Kw_new[k]
            d = 0.5 * (w_new[k] - w_prev[k])
            dw[k] = d
            w_ext += f[k] * d
            vb = 0.5 * (v_new[k] + v[k])
            w_damp += c[i] * vb * vb
    band_matvec(Mb, v_new, tmp)
    e_kin = 0.0
    for k in range(n * m):
        e_kin += v_new[k] * tmp[k]
    return 0.5 * e_kin, 0.5 * e_strain, w_ext, h * w_damp


@_jit
def cd_step_any(h, f, w, w_prev, v, C, energies, out, tmp):
    """:func:`cd_step` for C-contiguous states of shape (n,) or (n, m); ``out`` (4, ...) of
    the state's shape receives ``w_new, v_new, Kw_new, dw``."""
    o = out.reshape((4, w.size))
    return cd_step(h, f.ravel(), w.ravel(), w_prev.ravel(), v.ravel(), C, energies, o[0], o[1], o[2], o[3], tmp.ravel())


@_jit
def pile_step(h, F_head, Q_x, Q_y, q_x, q_y, q_z, s0, energies, C_ax, C_lat, f_ax, f_lat, g_ax, g_lat,
              w, w_prev, v, u, u_prev, vu, out_ax, out_lat, tmp_ax, tmp_lat):
    """A whole pile step in one call: the loads (gravity ``g``, ``F_head`` on node 0,
    ``Q`` on node 0, sleeve forces ``q_x, q_y`` (lateral) and ``q_z`` (axial) on nodes
    ``s0 ..``, written to ``f_ax``, ``f_lat``), the axial and the lateral :func:`cd_step` and
    the works of ``F_head``, ``Q`` and ``q`` (x, y and z together).  Returns the axial and the
    lateral energies (4 + 4) and the three works' increments."""
    n = g_ax.shape[0]
    for i in range(n):
        f_ax[i] = g_ax[i]
        f_lat[i, 0] = g_lat[i, 0]
        f_lat[i, 1] = g_lat[i, 1]
    f_ax[0] += F_head
    f_lat[0, 0] += Q_x
    f_lat[0, 1] += Q_y
    ns = q_x.shape[0]
    for i in range(ns):
        f_ax[s0 + i] += q_z[i]
        f_lat[s0 + i, 0] += q_x[i]
        f_lat[s0 + i, 1] += q_y[i]
    ea = cd_step_any(h, f_ax, w, w_prev, v, C_ax, energies, out_ax, tmp_ax)
    el = cd_step_any(h, f_lat, u, u_prev, vu, C_lat, energies, out_lat, tmp_lat)
    dW_F = dW_Q = dW_s = 0.0
    if energies:
        dw = out_ax[3]
        du = out_lat[3]
        dW_F = F_head * dw[0]
        dW_Q = Q_x * du[0, 0] + Q_y * du[0, 1]
        dW_z = 0.0
        for i in range(ns):
            dW_s += q_x[i] * du[s0 + i, 0] + q_y[i] * du[s0 + i, 1]
            dW_z += q_z[i] * dw[s0 + i]
        dW_s += dW_z
    return ea[0], ea[1], ea[2], ea[3], el[0], el[1], el[2], el[3], dW_F, dW_Q, dW_s


@_jit
def pile_outputs(w, v, vp, u, vu, vup, s0, EA_e, dz, i_head, gauges, u_s, du_s, N_g, e_ax, w_s, dw_s):
    """The pile's derived outputs in one call: lateral sleeve displacements ``u_s`` and
    velocities ``du_s`` (ns, 2) of nodes ``s0 ..``, gauge forces ``N_g``, axial strain energy
    per metre ``e_ax``, axial sleeve displacements ``w_s`` and velocities ``dw_s`` (ns,);
    returns (head velocity, head normal force).  Velocities are the state-only estimate
    ``(3 v_{n-1/2} - v_{n-3/2}) / 2``; forces ``-EA (w_{e+1} - w_e) / dz``.  The axial sleeve
    loop comes last on purpose: placed first it changed the compiled code enough to move the
    last bits of a Britannia run, which must stay bit-identical without friction."""
    ns = u_s.shape[0]
    for i in range(ns):
        for j in range(2):
            u_s[i, j] = u[s0 + i, j]
            du_s[i, j] = 1.5 * vu[s0 + i, j] - 0.5 * vup[s0 + i, j]
    for k in range(gauges.shape[0]):
        e = gauges[k]
        N_g[k] = -EA_e[e] * (w[e + 1] - w[e]) / dz
    for e in range(e_ax.shape[0]):
        eps = (w[e + 1] - w[e]) / dz
        e_ax[e] = 0.5 * EA_e[e] * eps * eps
    for i in range(w_s.shape[0]):
        w_s[i] = w[s0 + i]
        dw_s[i] = 1.5 * v[s0 + i] - 0.5 * vp[s0 + i]
    return 1.5 * v[0] - 0.5 * vp[0], -EA_e[i_head] * (w[i_head + 1] - w[i_head]) / dz


@_jit
def band_solve(C, r, out):
    """``out = (M + h/2 C)^-1 r`` by the factor packed in ``C`` (flat (n m,) views; ``out``
    may be ``r``)."""
    n = C.shape[1]
    m = r.shape[0] // n
    l1, l2, dinv = C[6], C[7], C[8]
    for j in range(m):
        # L y = r
        out[j] = r[j] * dinv[0]
        if n > 1:
            out[m + j] = (r[m + j] - l1[0] * out[j]) * dinv[1]
        for i in range(2, n):
            k = i * m + j
            out[k] = (r[k] - l1[i - 1] * out[k - m] - l2[i - 2] * out[k - 2 * m]) * dinv[i]
        # L^T a = y
        if n > 1:
            k = (n - 2) * m + j
            out[k + m] = out[k + m] * dinv[n - 1]
            out[k] = (out[k] - l1[n - 2] * out[k + m]) * dinv[n - 2]
        else:
            out[j] = out[j] * dinv[0]
        for i in range(n - 3, -1, -1):
            k = i * m + j
            out[k] = (out[k] - l1[i] * out[k + m] - l2[i] * out[k + 2 * m]) * dinv[i]


@_jit
def cd_kick(kick, h, a, w, v_base, C, out):
    """The step of an undamped system with the acceleration ``a`` known: ``v_new = v_base +
    kick a``, ``w_new = w + h v_new``, ``Kw_new = K w_new`` into ``out`` rows 0-2 (1-D states)."""
    n = w.shape[0]
    v_new, w_new = out[1], out[0]
    for k in range(n):
        vn = v_base[k] + kick * a[k]
        v_new[k] = vn
        w_new[k] = w[k] + h * vn
    band_matvec(C[0:5], w_new, out[2])


@_jit
def hammer_monitor(C, loads, Kw, w, v_base, kick, n_ram, m_row, f_g, a, v, Mv):
    """The hammer's monitoring at t_n in one call (1-D states): ``a = M^-1 (loads - K w)``,
    ``v = v_base + kick a``, ``Mv = M v``; returns (ram kinetic energy, kinetic energy, ram
    momentum, ``w . K w``, ``f_g . w``)."""
    n = w.shape[0]
    for k in range(n):
        Mv[k] = loads[k] - Kw[k]
    band_solve(C, Mv, a)
    for k in range(n):
        v[k] = v_base[k] + kick * a[k]
    band_matvec(C[10:15], v, Mv)
    e_ram = 0.0
    p_ram = 0.0
    for k in range(n_ram):
        e_ram += v[k] * Mv[k]
        p_ram += m_row[k] * v[k]
    e_kin = e_ram
    wkw = 0.0
    fgw = 0.0
    for k in range(n):
        if k >= n_ram:
            e_kin += v[k] * Mv[k]
        wkw += w[k] * Kw[k]
        fgw += f_g[k] * w[k]
    return 0.5 * e_ram, 0.5 * e_kin, p_ram, wkw, fgw


@_jit
def hammer_contacts(w, w_f, released, iR, iS, iA, kA, kH):
    """The hammer's non-tension springs at ``w`` with the follower top at ``w_f``:
    (P_RA, P_H, F, d_RA, d_AF), compression positive (:meth:`HammerModel._contacts`)."""
    w_a = w[iA]
    d_ra = w[iR] - w_a
    p_ra = kA * d_ra if (d_ra > 0.0 and not released) else 0.0
    d_sh = w[iS] - w_a
    p_sh = kH * d_sh if d_sh > 0.0 else 0.0
    d_af = w_a - w_f
    f = kA * d_af if d_af > 0.0 else 0.0
    return p_ra, p_sh, f, d_ra, d_af


@_jit
def hammer_loads(f_g, p_ra, p_sh, f, iR, iS, iA, loads):
    for k in range(f_g.shape[0]):
        loads[k] = f_g[k]
    loads[iR] -= p_ra
    loads[iS] -= p_sh
    loads[iA] += p_ra + p_sh - f


@_jit
def hammer_staggered(C, w, w_prev, Kw, v_half, f_g, tmp):
    """The hammer's discrete energy terms at t_n - h/2 (the integrator's staggered energy):
    returns (``v_{n-1/2} . M v_{n-1/2}``, ``w_{n-1} . K w_n``, ``f_g . (w_{n-1} + w_n) / 2``);
    ``tmp`` scratch of the state's size."""
    band_matvec(C[10:15], v_half, tmp)
    e_kin = 0.0
    wkw = 0.0
    fg0 = 0.0
    fg1 = 0.0
    for k in range(w.shape[0]):
        e_kin += v_half[k] * tmp[k]
        wkw += w_prev[k] * Kw[k]
        fg0 += f_g[k] * w[k]
        fg1 += f_g[k] * w_prev[k]
    return e_kin, wkw, 0.5 * (fg0 + fg1)


@_jit
def hammer_step(h, w_f, cached, C, w, Kw, v_half, v_base, kick, f_g, m_row, hp, flags, loads, a, out):
    """One leapfrog step of the hammer (:meth:`HammerModel.step`, one internal step): the
    contacts, loads and ``a`` at t_n unless ``cached`` (then ``loads``, ``a`` hold them), the
    contact flags ``flags`` = [ram made, ram released, blow over, second impact allowed,
    steps taken > 0] updated in place, the kick ``v_new = v_base + kick a`` into ``out``
    (``hp`` = (n_ram, i_R, i_S, i_A, k_A, k_H, m_ram)).  Returns (P_RA, P_H, F_head) at t_n."""
    nR, iR, iS, iA = int(hp[0]), int(hp[1]), int(hp[2]), int(hp[3])
    p_ra, p_sh, f, d_ra, d_af = hammer_contacts(w, w_f, flags[1] != 0, iR, iS, iA, hp[4], hp[5])
    if not cached:
        hammer_loads(f_g, p_ra, p_sh, f, iR, iS, iA, loads)
        r = out[3]
        for k in range(w.shape[0]):
            r[k] = loads[k] - Kw[k]
        band_solve(C, r, a)
    hammer_flags(d_ra, d_af, v_half, m_row, hp, flags)
    cd_kick(kick, h, a, w, v_base, C, out)
    return p_ra, p_sh, f


@_jit
def hammer_flags(d_ra, d_af, v_half, m_row, hp, flags):
    """The contact flags of a step from t_n (:meth:`HammerModel._update_flags`), in place."""
    if d_ra > 0.0:
        flags[0] = 1
    elif flags[0] != 0 and flags[1] == 0 and flags[3] == 0 and flags[4] != 0:
        p = 0.0
        for k in range(int(hp[0])):
            p += m_row[k] * v_half[k]
        if p <= hp[6] * v_half[int(hp[3])]:
            flags[1] = 1
    if flags[0] != 0 and d_af <= 0.0:
        flags[2] = 1
    flags[4] = 1


#: layout of the hammer's scalar array (kernels.hammer_macro, HammerModel._sc)
HAMMER_BK = 24  # 3 bookkeeping slots of 8, one per state of the ring
HAMMER_SC = 65  # 48-58 the outputs, 59 the work, 60-64 the state outputs after the step


@_jit
def hammer_outputs(sc, flags, w_f, b):
    """The hammer's outputs at t_n from the contact and monitoring values in ``sc`` 8-17
    (:func:`hammer_macro`), into ``sc`` 48-58: F_head, Q, Q_x, Q_y, anvil-follower contact,
    v_ram, E_ram_kin, E_kin, E_strain, E_pot, W_follower (:meth:`HammerModel.evaluate`),
    59 the work up to t_n.
    In: 7 E_pot(t0), 20-22 sin(alpha), cos and sin(azimuth), 23 monitor (0: the energy
    and work outputs are NaN), ``b``..``b + 7`` the bookkeeping (W, F_prev, F_store, P_RA
    and P_H of the last step, w_head of the last step and of the one before, a step taken)."""
    p_ra, p_sh, f = sc[8], sc[9], sc[10]
    q = f * sc[20] if flags[2] == 0 else 0.0
    sc[48], sc[49], sc[50], sc[51] = f, q, q * sc[21], q * sc[22]
    sc[52] = 1.0 if f > 0.0 else 0.0
    sc[53] = sc[15] / sc[6]
    has = sc[b + 7] != 0.0
    # the centred work of F_head up to the last step (59: kept when not reported)
    sc[59] = sc[b] + 0.5 * sc[b + 1] * (w_f - sc[b + 6]) if has else sc[b]
    if sc[23] == 0.0:
        for k in range(54, 59):
            sc[k] = np.nan
        return
    sc[58] = sc[59]
    kA, kH = sc[4], sc[5]
    f_p, pra_p, psh_p = (sc[b + 2], sc[b + 3], sc[b + 4]) if has else (f, p_ra, p_sh)
    sc[54], sc[55] = sc[13], sc[14]
    sc[56] = 0.5 * sc[16] + 0.5 * (pra_p * p_ra / kA + f_p * f / kA + psh_p * p_sh / kH)
    sc[57] = sc[7] - sc[17]


@_jit
def hammer_macro(CG, R, V, F, sc, g, w_f, h, h_last):
    """The hammer's whole macro step in one call, on few packed arguments (numba's dispatch
    costs per argument): the outputs at t_n and, with ``h > 0``, the leapfrog step that
    follows (:meth:`structural.hammer_model.HammerModel.evaluate` and ``step``, one internal
    step; the numpy branch there is the same arithmetic).

    ``CG`` (17, n): :func:`pack` rows and ``f_g``, ``m_row`` (zero-padded); ``R`` (3, 3, n):
    a ring of states (w, v_half, Kw), generation ``g`` current and ``g - 1`` its previous
    (``w_prev``), the step written into ``g + 1``; ``V`` (5, n): loads, a, v, M v, v0;
    ``F`` (2, 5) int: the flags of :func:`hammer_step` now (row 0) and after the step
    (row 1); ``sc``: in 0-6 (n_ram, i_R, i_S, i_A, k_A, k_H, m_ram), out 8-17 the five
    contact values, ram kinetic energy, kinetic energy (staggered), ram momentum,
    ``w_prev . K w``, ``f_g . (w + w_prev)/2``, 18 the contact events of the step (1: the
    ram-anvil, 2: the casing-anvil spring changed sign strictly within it), 19 whether the
    flags changed; the outputs of :func:`hammer_outputs` (48-59) from the bookkeeping slot
    of generation ``g`` (``24 + 8 g``), and with the step the bookkeeping after it into the
    slot of ``g + 1``, the anvil's displacement and the ram-anvil and casing-anvil gaps
    after it (60-62), and the flags ram released and blow over after it (63, 64).  Before
    the first step (flag 4 clear) the velocity is ``v0``."""
    nR, iR, iS, iA = int(sc[0]), int(sc[1]), int(sc[2]), int(sc[3])
    gp = (g + 2) % 3
    gn = (g + 1) % 3
    w, v_half, Kw, w_prev = R[g, 0], R[g, 1], R[g, 2], R[gp, 0]
    f_g, m_row = CG[15], CG[16]
    loads, a, v, Mv = V[0], V[1], V[2], V[3]
    flags, flags_new = F[0], F[1]
    started = flags[4] != 0
    v_base = v_half if started else V[4]
    p_ra, p_sh, f, d_ra, d_af = hammer_contacts(w, w_f, flags[1] != 0, iR, iS, iA, sc[4], sc[5])
    hammer_loads(f_g, p_ra, p_sh, f, iR, iS, iA, loads)
    # hammer_monitor and hammer_staggered with one M product: M v_n = M v_base + kick r,
    # r = loads - K w = M a_n (equal to round-off)
    n = w.shape[0]
    for k in range(n):
        v[k] = loads[k] - Kw[k]
    band_solve(CG, v, a)
    band_matvec(CG[10:15], v_base, Mv)
    kick = 0.5 * h_last if started else 0.0
    e_ram = p_ram = e_kin = wkw = fg0 = fg1 = 0.0
    for k in range(n):
        vk = v_base[k] + kick * a[k]
        if k < nR:
            e_ram += vk * (Mv[k] + kick * v[k])
            p_ram += m_row[k] * vk
        e_kin += v_base[k] * Mv[k]
        wkw += w_prev[k] * Kw[k]
        fg0 += f_g[k] * w[k]
        fg1 += f_g[k] * w_prev[k]
        v[k] = vk
    sc[8], sc[9], sc[10], sc[11], sc[12] = p_ra, p_sh, f, d_ra, d_af
    sc[13], sc[14], sc[15], sc[16], sc[17] = 0.5 * e_ram, 0.5 * e_kin, p_ram, wkw, 0.5 * (fg0 + fg1)
    sc[18] = 0.0
    sc[19] = 0.0
    b = HAMMER_BK + 8 * g
    hammer_outputs(sc, flags, w_f, b)
    if h > 0.0:
        for k in range(5):
            flags_new[k] = flags[k]
        hammer_step(h, w_f, True, CG, w, Kw, v_half, v_base, h if started else 0.5 * h, f_g, m_row, sc, flags_new,
                    loads, a, R[gn])
        _hammer_after_step(sc, flags, flags_new, w, R[gn, 0], b, HAMMER_BK + 8 * gn, w_f)


@_jit
def _hammer_after_step(sc, flags, flags_new, w, wn, b, bn, w_f):
    """:func:`hammer_macro`'s results of a step (``w`` -> ``wn``): the bookkeeping for the
    state after it (slot ``bn``, from slot ``b``), the contact events, whether the flags
    changed, the state outputs and flags after it."""
    iR, iS, iA = int(sc[1]), int(sc[2]), int(sc[3])
    # the work booked up to t_n and t_n's forces
    sc[bn] = sc[59]
    sc[bn + 1], sc[bn + 2], sc[bn + 3], sc[bn + 4] = sc[10], sc[10], sc[8], sc[9]
    sc[bn + 5], sc[bn + 6], sc[bn + 7] = w_f, sc[b + 5] if sc[b + 7] != 0.0 else w_f, 1.0
    ev = 0.0
    if (w[iS] - w[iA]) * (wn[iS] - wn[iA]) < 0.0:
        ev += 2.0
    if flags[1] == 0 and (w[iR] - w[iA]) * (wn[iR] - wn[iA]) < 0.0:
        ev += 1.0
    sc[18] = ev
    sc[19] = 0.0
    for k in range(5):
        if flags_new[k] != flags[k]:
            sc[19] = 1.0
    # the state outputs at t_n+1 (HammerModel.state_outputs)
    sc[60], sc[61], sc[62] = wn[iA], wn[iR] - wn[iA], wn[iS] - wn[iA]
    sc[63], sc[64] = flags_new[1], flags_new[2]


@_jit
def hammer_reeval(CG, R, V, F, sc, g, w_f, h):
    """:func:`hammer_macro` again on the same state and step ``h > 0`` for another follower
    top ``w_f`` (the master propagating its inputs): only the anvil-follower spring depends
    on ``w_f``, and the anvil is a node of its own in ``M`` and ``K`` (no coupling terms),
    so only the anvil's acceleration, velocity and displacement, the flags, the outputs
    and the bookkeeping change; the results equal a full call's to the bit."""
    iR, iS, iA = int(sc[1]), int(sc[2]), int(sc[3])
    gn = (g + 1) % 3
    w, v_half = R[g, 0], R[g, 1]
    wn = R[gn]
    flags, flags_new = F[0], F[1]
    started = flags[4] != 0
    v_base = v_half if started else V[4]
    loads, a = V[0], V[1]
    p_ra, p_sh, f, d_ra, d_af = hammer_contacts(w, w_f, flags[1] != 0, iR, iS, iA, sc[4], sc[5])
    loads[iA] = CG[15, iA]
    loads[iA] += p_ra + p_sh - f
    a[iA] = ((loads[iA] - R[g, 2, iA]) * CG[8, iA]) * CG[8, iA]  # band_solve on a node of its own
    sc[10], sc[12] = f, d_af
    b = HAMMER_BK + 8 * g
    hammer_outputs(sc, flags, w_f, b)
    for k in range(5):
        flags_new[k] = flags[k]
    hammer_flags(d_ra, d_af, v_half, CG[16], sc, flags_new)
    vn = v_base[iA] + (h if started else 0.5 * h) * a[iA]
    wn[1, iA] = vn
    wn[0, iA] = w[iA] + h * vn
    _hammer_after_step(sc, flags, flags_new, w, wn[0], b, HAMMER_BK + 8 * gn, w_f)


@_jit
def cd_step_diag(h, f, w, w_prev, v, Kw, k, inv, c, mass, energies, out):
    """One central-difference step of a diagonal system (1-D states): ``a = inv (f - K w - c v)``
    with ``inv = 1/(mass + h/2 c)``; ``out`` rows (w_new, v_new, K w_new, dw); returns the
    energies as :func:`cd_step`."""
    e_kin = e_strain = w_ext = w_damp = 0.0
    for i in range(w.shape[0]):
        vn = v[i] + h * (inv[i] * (f[i] - Kw[i] - c[i] * v[i]))
        wn = w[i] + h * vn
        kwn = k[i] * wn
        out[0, i] = wn
        out[1, i] = vn
        out[2, i] = kwn
        if energies:
            d = 0.5 * (wn - w_prev[i])
            out[3, i] = d
            w_ext += f[i] * d
            vb = 0.5 * (vn + v[i])
            w_damp += c[i] * vb * vb
            e_kin += mass[i] * vn * vn
            e_strain += w[i] * kwn
    return 0.5 * e_kin, 0.5 * e_strain, w_ext, h * w_damp


@_jit
def modal_step(h, loads, G, f_g, w, w_prev, v, Kw, k, inv, c, mass, energies, out, f, f_s, motion):
    """The template's step in one call: modal sleeve force ``f_s = G^T loads``, total modal
    force ``f = f_s + f_g``, :func:`cd_step_diag`, the works of ``f_s`` and ``f_g``, and the
    boundary motion at t_n+1 into ``motion`` (2, nr): ``G w_{n+1}`` and ``G`` times the
    velocity estimate ``(3 v_{n+1/2} - v_{n-1/2}) / 2``.
    Returns the four energies of :func:`cd_step_diag` and the two works' increments."""
    nr, m = G.shape
    for i in range(m):
        s = 0.0
        for r in range(nr):
            s += G[r, i] * loads[r]
        f_s[i] = s
        f[i] = s + f_g[i]
    e = cd_step_diag(h, f, w, w_prev, v, Kw, k, inv, c, mass, energies, out)
    for r in range(nr):
        su = 0.0
        sv = 0.0
        for i in range(m):
            su += G[r, i] * out[0, i]
            sv += G[r, i] * (1.5 * out[1, i] - 0.5 * v[i])
        motion[0, r] = su
        motion[1, r] = sv
    dws = dwg = 0.0
    if energies:
        dq = out[3]
        for i in range(m):
            dws += f_s[i] * dq[i]
            dwg += f_g[i] * dq[i]
    return e[0], e[1], e[2], e[3], dws, dwg


@_jit
def dot(x, y):
    """``x . y`` summed in index order (the order of the kernels' own sums)."""
    s = 0.0
    for k in range(x.shape[0]):
        s += x[k] * y[k]
    return s


def compiled() -> bool:
    """True when the kernels run compiled (numba installed and not disabled)."""
    return NUMBA
