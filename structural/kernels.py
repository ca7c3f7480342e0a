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

__all__ = ["NUMBA", "P", "band", "half_bandwidth", "cholesky_band", "band_matvec", "pack", "cd_step", "cd_step_any", "pile_step", "compiled"]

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
def band_matvec(B, x, out):
    """``out = A x`` for ``A`` in band storage ``B`` (half-bandwidth 2); ``x``, ``out`` flat
    (n m,) views of (n, m) C-ordered blocks, one product per column."""
    n = B.shape[1]
    m = x.shape[0] // n
    b0, b1, b2, b3, b4 = B[0], B[1], B[2], B[3], B[4]
    for j in range(m):
        for i in range(n):
            if 2 <= i < n - 2:
                k = i * m + j
                out[k] = (b0[i] * x[k - 2 * m] + b1[i] * x[k - m] + b2[i] * x[k]
                          + b3[i] * x[k + m] + b4[i] * x[k + 2 * m])
            else:
                s = 0.0
                for d in range(5):
                    r = i + d - 2
                    if 0 <= r < n:
                        s += B[d, i] * x[r * m + j]
                out[i * m + j] = s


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
    l1, l2, dinv, c = C[6], C[7], C[8], C[9]
    Mb = C[10:15]
    r = v_new  # the right-hand side, solved in place
    band_matvec(Kb, w, r)
    for j in range(m):
        for i in range(n):
            k = i * m + j
            r[k] = f[k] - r[k] - c[i] * v[k]
        # L y = r, then L^T a = y
        for i in range(n):
            k = i * m + j
            s = r[k]
            if i >= 1:
                s -= l1[i - 1] * r[k - m]
            if i >= 2:
                s -= l2[i - 2] * r[k - 2 * m]
            r[k] = s * dinv[i]
        for i in range(n - 1, -1, -1):
            k = i * m + j
            s = r[k]
            if i + 1 < n:
                s -= l1[i] * r[k + m]
            if i + 2 < n:
                s -= l2[i] * r[k + 2 * m]
            r[k] = s * dinv[i]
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
def pile_step(h, F_head, Q_x, Q_y, q_x, q_y, s0, energies, C_ax, C_lat, f_ax, f_lat, g_ax, g_lat,
              w, w_prev, v, u, u_prev, vu, out_ax, out_lat, tmp_ax, tmp_lat):
    """A whole pile step in one call: the loads (gravity ``g``, ``F_head`` on node 0,
    ``Q`` on node 0, sleeve forces ``q`` on nodes ``s0 ..``, written to ``f_ax``, ``f_lat``),
    the axial and the lateral :func:`cd_step` and the works of ``F_head``, ``Q`` and ``q``.
    Returns the axial and the lateral energies (4 + 4) and the three works' increments."""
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
        for i in range(ns):
            dW_s += q_x[i] * du[s0 + i, 0] + q_y[i] * du[s0 + i, 1]
    return ea[0], ea[1], ea[2], ea[3], el[0], el[1], el[2], el[3], dW_F, dW_Q, dW_s


def compiled() -> bool:
    """True when the kernels run compiled (numba installed and not disabled)."""
    return NUMBA
