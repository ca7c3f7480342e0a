"""Modal bases (full or Craig-Bampton) and the per-mode mass of the template's time scheme.

Basis
    :func:`full_modes` solves ``K x = omega^2 M x`` for every DOF; :func:`craig_bampton`
    reduces first: the boundary DOFs (the coupled sleeves' six each) are kept, the interior
    moves with the static constraint modes ``-K_ii^-1 K_ib`` plus the fixed-interface modes
    below a cut-off frequency, plus optional load-dependent Ritz vectors (the static
    response to gravity, so that the reduced model's self-weight deflection is the full
    model's exactly; static responses to boundary loads are exact through the constraint
    modes).  The reduced pair is diagonalised again, so both cases end as mass-normalised
    modes ``Phi`` (physical = ``Phi q``) with circular frequencies ``omega``.

Time scheme (:func:`modal_mass`)
    Each mode ``q'' + c q' + omega^2 q = f`` (``c = alpha + beta omega^2`` from Rayleigh
    damping) is advanced by the one central-difference integrator
    (:class:`structural.integrators.CentralDifference`, diagonal system) on a per-mode
    scaled mass::

        mu (w_{n+1/2} - w_{n-1/2}) / h + c (w_{n+1/2} + w_{n-1/2}) / 2 = f_n - omega^2 q_n,
        q_{n+1} = q_n + h w_{n+1/2},        mu = 1 / sinc^2(omega h / 2),

    i.e. Gautschi's trigonometric two-step scheme ``q_{n+1} - 2 cos(omega h) q_n + q_{n-1}
    = 2 (1 - cos(omega h)) / omega^2 f_n``: exact for the mode's own stiffness under a
    force constant over the step (no period error, stable alone for every h), and for the
    external (contact) force at t_n it is the leapfrog the hammer and pile use, so the
    master's coupling (inputs at t_n, advance t_n -> t_n + h) keeps the central-difference
    stability of the coupled system.  Its discrete energy

        E_{n+1/2} = 1/2 sum mu w_{n+1/2}^2 + 1/2 sum omega^2 q_n q_{n+1}

    changes exactly (to round-off) by the work ``f_n . (q_{n+1} - q_{n-1}) / 2`` minus the
    dissipation ``h c wbar^2``, so the energy outputs close.  Velocity at t_n is the
    explicit estimate ``(3 w_{n-1/2} - w_{n-3/2}) / 2`` (a state: no input needed);
    acceleration at t_n is ``(w_{n+1/2} - w_{n-1/2}) / h``, which depends on ``f_n``.
"""

from __future__ import annotations

import math

import attrs
import numpy as np
import scipy.linalg as sla

from .checks import SpecError

__all__ = ["ModalBasis", "full_modes", "craig_bampton", "rayleigh_coefficients", "modal_mass"]


@attrs.frozen
class ModalBasis:
    """Mass-normalised modes ``phi`` (n_dof x n_modes) and circular frequencies (rad/s)."""

    phi: np.ndarray
    omega: np.ndarray
    kind: str = "full"
    n_fixed_interface: int = 0

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.omega / (2 * math.pi)


def _eig(K: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    w2, X = sla.eigh(K, M)
    # rigid-body modes (no supports) come out as tiny +-; they are zero-frequency modes
    w2 = np.where(w2 < 1e-9 * max(float(np.max(np.abs(w2))), 1.0), 0.0, w2)
    return np.sqrt(w2), X


def full_modes(M: np.ndarray, K: np.ndarray) -> ModalBasis:
    """Every mode of the pair (dense ``M``, ``K`` over the free DOFs)."""
    omega, X = _eig(K, M)
    return ModalBasis(phi=X, omega=omega, kind="full")


def craig_bampton(M: np.ndarray, K: np.ndarray, boundary: np.ndarray, cutoff_hz: float,
                  ritz: list[np.ndarray] | None = None) -> ModalBasis:
    """Craig-Bampton reduction on ``boundary`` DOFs with fixed-interface modes below ``cutoff_hz``.

    ``ritz``: extra static shapes (full-length vectors) added to the basis after
    M-orthogonalisation against it, e.g. the self-weight deflection.
    """
    if not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise SpecError(f"craig_bampton: cutoff_hz = {cutoff_hz!r}; expected a finite number > 0")
    n = K.shape[0]
    b = np.asarray(boundary, int)
    i = np.setdiff1d(np.arange(n), b)
    Kii, Kib = K[np.ix_(i, i)], K[np.ix_(i, b)]
    Mii = M[np.ix_(i, i)]
    psi = -sla.solve(Kii, Kib, assume_a="pos")
    w2, X = sla.eigh(Kii, Mii)
    keep = np.sqrt(np.maximum(w2, 0.0)) <= 2 * math.pi * cutoff_hz
    T = np.zeros((n, len(b) + int(keep.sum())))
    T[b, np.arange(len(b))] = 1.0
    T[np.ix_(i, np.arange(len(b)))] = psi
    T[np.ix_(i, np.arange(len(b), T.shape[1]))] = X[:, keep]
    for r in ritz or []:
        r = np.asarray(r, float).copy()
        for _ in range(2):  # Gram-Schmidt twice in the M inner product
            r -= T @ sla.solve(T.T @ M @ T, T.T @ (M @ r), assume_a="pos")
        nr = math.sqrt(max(float(r @ M @ r), 0.0))
        if nr > 1e-12 * math.sqrt(max(float(np.diag(M).sum()), 1e-300)):
            T = np.column_stack([T, r / nr])
    omega, Y = _eig(T.T @ K @ T, T.T @ M @ T)
    return ModalBasis(phi=T @ Y, omega=omega, kind="craig_bampton", n_fixed_interface=int(keep.sum()))


def rayleigh_coefficients(f1: float, f2: float, zeta1: float, zeta2: float) -> tuple[float, float]:
    """``alpha, beta`` of ``C = alpha M + beta K`` giving ratios ``zeta1, zeta2`` at ``f1, f2`` (Hz)."""
    w1, w2 = 2 * math.pi * f1, 2 * math.pi * f2
    if not (w1 > 0 and w2 > 0 and w1 != w2):
        raise SpecError(f"rayleigh_coefficients: frequencies {f1!r}, {f2!r} Hz must be > 0 and different")
    A = np.array([[1 / (2 * w1), w1 / 2], [1 / (2 * w2), w2 / 2]])
    alpha, beta = np.linalg.solve(A, [zeta1, zeta2])
    return float(alpha), float(beta)


def modal_mass(omega: np.ndarray, h: float) -> np.ndarray:
    """Per-mode scaled mass ``mu = 1 / sinc^2(omega h / 2)`` of the modal scheme (module notes)
    for unit modal masses; 1 for zero-frequency modes and for ``h = 0``."""
    x = np.asarray(omega, float) * (h / 2)
    sinc = np.ones_like(x)
    nz = x > 0
    sinc[nz] = np.sin(x[nz]) / x[nz]
    return 1.0 / sinc**2
