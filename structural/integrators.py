"""The one time integrator of the structural models: central differences (leapfrog).

For ``M a + C v + K w = f`` with symmetric ``M`` (need not be diagonal), ``K`` and ``C``
(a diagonal given as a vector, or a matrix), one step from t_n to t_n + h is::

    (M + h/2 C) v_{n+1/2} = (M - h/2 C) v_{n-1/2} + h (f_n - K w_n),
    w_{n+1} = w_n + h v_{n+1/2},

i.e. the dashpots act on the mean of the two half-step velocities, which keeps the scheme
explicit in ``K`` and unconditionally stable in ``C``; the limit is the undamped one,
``h < 2 / omega_max`` (:func:`stable_step`).  ``M + h/2 C`` is factorised once per step
size (:class:`~structural.stepcache.StepCache`, sizes equal to round-off share it).

Start: :meth:`CentralDifference.reset` with ``w0`` at rest means ``v_{-1/2} = 0`` (the
start from static equilibrium); with ``v0`` the first step is half a kick from ``v0``,
``v_{1/2} = v0 + h/2 a_0``.  Velocities at t_n (:meth:`CentralDifference.velocity`): the
explicit second-order estimate ``(3 v_{n-1/2} - v_{n-3/2}) / 2`` from the state alone, or,
given the loads at t_n, ``v_{n-1/2} + h/2 a_n`` with ``a_n`` from the same factorisation.

Energy (``energies=True``): the scheme conserves, to round-off, the discrete energy
``E_{n+1/2} = 1/2 v_{n+1/2}^T M v_{n+1/2} + 1/2 w_n^T K w_{n+1}`` with

    E_{n+1/2} - E_{n-1/2} = f_n . (w_{n+1} - w_{n-1}) / 2 - h vbar^T C vbar,

``vbar = (v_{n+1/2} + v_{n-1/2}) / 2``; ``E_kin``, ``E_strain``, ``W_ext`` and ``W_damp``
are these terms summed, and ``dw`` holds the last centred increment
``(w_{n+1} - w_{n-1}) / 2`` for the works of individual loads.  With ``energies=False``
none of this is computed (the state and the motion are the same).

The state may be a vector ``(n,)`` or a block ``(n, m)`` of ``m`` independent load cases
on the same matrices (the two lateral planes of a pile): every operation is columnwise.
See docs/physics.md for where each model uses it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .stepcache import Solver, StepCache, factorise

__all__ = ["CentralDifference", "stable_step"]

_DENSE_EIG_LIMIT = 1500


def stable_step(M: Any, K: Any) -> float:
    """Central-difference stability limit ``2 / omega_max`` of ``M a + K w = f`` (s).

    ``omega_max^2`` is the largest eigenvalue of ``K x = lambda M x`` for the actual
    matrices (dense solver up to 1500 unknowns, Lanczos above); ``inf`` if ``K`` has no
    positive eigenvalue.
    """
    n = M.shape[0]
    if n <= _DENSE_EIG_LIMIT:
        Kd = K.toarray() if sp.issparse(K) else np.asarray(K, float)
        Md = M.toarray() if sp.issparse(M) else np.asarray(M, float)
        top = sla.eigh(Kd, Md, eigvals_only=True, subset_by_index=[n - 1, n - 1])[0]
    else:
        top = spla.eigsh(sp.csc_matrix(K), k=1, M=sp.csc_matrix(M), which="LA", return_eigenvectors=False, tol=1e-8)[0]
    top = float(top)
    return 2.0 / math.sqrt(top) if top > 0 else math.inf


class CentralDifference:
    """State and step of ``M a + C v + K w = f`` (see the module docstring for the scheme).

    ``M``, ``K``: square (sparse or dense) matrices; ``c``: ``None`` (undamped), a vector
    (diagonal dashpots) or a matrix.  ``shape`` is the state's shape, ``(n,)`` or ``(n, m)``.
    Attributes after each :meth:`step`: ``w`` (w_{n+1}), ``w_prev`` (w_n), ``v_half``
    (v_{n+1/2}), ``v_half_prev``, ``Kw`` (K w_{n+1}), ``h_last``, ``steps``; with energies
    ``E_kin``, ``E_strain``, ``W_ext``, ``W_damp``, ``dw``.  Arrays are rebound, never
    mutated, so a caller may keep references (views) to a previous state.
    """

    def __init__(self, M: Any, K: Any, c: Any = None, *, shape: tuple[int, ...] | None = None,
                 energies: bool = True, rtol: float = 1e-9):
        n = M.shape[0]
        if M.shape != (n, n) or K.shape != (n, n):
            raise ValueError(f"CentralDifference: M {M.shape} and K {K.shape} must be square and of one size")
        self.M, self.K = M, K
        self.n = n
        self.shape = (n,) if shape is None else tuple(shape)
        if self.shape[0] != n or len(self.shape) > 2:
            raise ValueError(f"CentralDifference: shape {self.shape!r}; expected ({n},) or ({n}, m)")
        if c is None:
            self._c_vec = None
            self._C = None
        elif sp.issparse(c) or (isinstance(c, np.ndarray) and c.ndim == 2):
            self._c_vec, self._C = None, c
        else:
            cv = np.asarray(c, float)
            if cv.shape != (n,):
                raise ValueError(f"CentralDifference: dashpot vector of shape {cv.shape}; expected ({n},)")
            self._c_vec = cv if len(self.shape) == 1 else cv[:, None]
            self._C = None
        self.energies = energies
        self._undamped = self._c_vec is None and self._C is None
        self._m_solver: Solver | None = None
        self._cache: StepCache[Solver] = StepCache(self._factorise, rtol=rtol)
        self.reset()

    # ------------------------------------------------------------------ set-up
    def _damp(self, v: np.ndarray) -> np.ndarray | float:
        if self._c_vec is not None:
            return self._c_vec * v
        if self._C is not None:
            return self._C @ v
        return 0.0

    def _factorise(self, h: float) -> Solver:
        if self._c_vec is not None:
            c = self._c_vec.ravel()
            A = self.M + (sp.diags(0.5 * h * c) if sp.issparse(self.M) else np.diag(0.5 * h * c))
        elif self._C is not None:
            A = self.M + 0.5 * h * self._C
        else:
            A = self.M
        return factorise(A)

    def solver(self, h: float) -> Solver:
        """The (cached) solver of ``M + h/2 C`` for step ``h`` (undamped: of ``M``, built once)."""
        if self._undamped:
            if self._m_solver is None:
                self._m_solver = factorise(self.M)
            return self._m_solver
        return self._cache.get(h)

    @property
    def factorisations(self) -> int:
        """How many times ``M + h/2 C`` (or ``M``) has been factorised."""
        return self._cache.builds + (self._m_solver is not None)

    def reset(self, w0: np.ndarray | None = None, v0: np.ndarray | None = None) -> None:
        """State ``w0`` (default zero); at rest (``v_{-1/2} = 0``) or, with ``v0``, moving at ``v0``."""
        self.w = np.zeros(self.shape) if w0 is None else np.array(w0, float).reshape(self.shape)
        self.w_prev = self.w
        self.v_half = np.zeros(self.shape)
        self.v_half_prev = self.v_half
        self.v0 = None if v0 is None else np.array(v0, float).reshape(self.shape)
        self.Kw = self.K @ self.w
        self.h_last: float | None = None
        self.steps = 0
        self.W_ext = 0.0
        self.W_damp = 0.0
        self.dw = np.zeros(self.shape)
        self.E_kin = 0.0 if self.v0 is None else 0.5 * float(np.vdot(self.v0, self.M @ self.v0))
        self.E_strain = 0.5 * float(np.vdot(self.w, self.Kw))

    # ------------------------------------------------------------------ step
    def _rhs(self, f: np.ndarray, v: np.ndarray) -> np.ndarray:
        r = f - self.Kw
        if not self._undamped:
            r -= self._damp(v)
        return r

    def step(self, h: float, f: np.ndarray, a: np.ndarray | None = None) -> None:
        """Advance t_n -> t_n + h with the loads ``f`` (shape of the state) held at t_n.

        ``a``: for an undamped system, ``M^-1 (f - K w_n)`` if the caller already has it
        (:meth:`acceleration`), saving the solve; the result is the same to the bit.
        """
        if a is None or not self._undamped:
            S = self.solver(h)
            v_ref = self.v_half if self.v0 is None else self.v0
            a = S.solve(self._rhs(f, v_ref))
        if self.v0 is None:
            v_old = self.v_half
            v_new = v_old + h * a
        else:  # first step from a given velocity: half a kick
            v0 = self.v0
            half = (0.5 * h) * a
            v_old, v_new = v0 - half, v0 + half
            self.v0 = None
        w_new = self.w + h * v_new
        Kw_new = self.K @ w_new
        if self.energies:
            vbar = 0.5 * (v_new + v_old)
            dw = 0.5 * (w_new - self.w_prev)
            self.dw = dw
            self.W_ext += float(np.vdot(f, dw))
            if not self._undamped:
                self.W_damp += h * float(np.vdot(vbar, self._damp(vbar)))
            self.E_kin = 0.5 * float(np.vdot(v_new, self.M @ v_new))
            self.E_strain = 0.5 * float(np.vdot(self.w, Kw_new))
        self.w_prev, self.w, self.Kw = self.w, w_new, Kw_new
        self.v_half_prev, self.v_half = v_old, v_new
        self.h_last = h
        self.steps += 1

    # ------------------------------------------------------------------ velocity at t_n
    def velocity(self, f: np.ndarray | None = None, a: np.ndarray | None = None) -> np.ndarray:
        """Second-order velocity at the current time t_n.

        Without loads: ``(3 v_{n-1/2} - v_{n-3/2}) / 2``, a function of the state only (so a
        velocity output needs no input).  With the loads ``f`` at t_n:
        ``v_{n-1/2} + h/2 a_n``, from ``(M + h/2 C) v_n = M v_{n-1/2} + h/2 (f - K w_n)``
        (``a``: :meth:`acceleration` instead of ``f``, undamped systems).  Before the first
        step: ``v0`` (or zero at rest).
        """
        if self.steps == 0:
            return np.zeros(self.shape) if self.v0 is None else self.v0.copy()
        h = self.h_last
        if a is not None and self._undamped:
            return self.v_half + (0.5 * h) * a
        if f is None:
            return 1.5 * self.v_half - 0.5 * self.v_half_prev
        return self.v_half + (0.5 * h) * self.solver(h).solve(self._rhs(f, self.v_half))

    def acceleration(self, f: np.ndarray) -> np.ndarray:
        """``M^-1 (f - K w_n - C v_n)`` at the current state, ``v_n`` from :meth:`velocity`."""
        if self._m_solver is None:
            self._m_solver = factorise(self.M)
        if self._undamped:
            return self._m_solver.solve(f - self.Kw)
        return self._m_solver.solve(f - self.Kw - self._damp(self.velocity()))

    # ------------------------------------------------------------------ state
    _STATE = ("w", "w_prev", "v_half", "v_half_prev", "v0", "Kw", "h_last", "steps", "W_ext", "W_damp", "dw",
              "E_kin", "E_strain")

    def get_state(self) -> dict[str, Any]:
        """A copy of the state (no matrices)."""
        return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k in self._STATE for v in (getattr(self, k),)}

    def set_state(self, state: dict[str, Any]) -> None:
        for k, v in state.items():
            setattr(self, k, v.copy() if isinstance(v, np.ndarray) else v)
