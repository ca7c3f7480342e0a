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

Diagonal systems (modal coordinates) pass ``M`` and ``K`` as vectors: every operation is
then elementwise, no matrix product and no solve.  ``M`` may also be a function ``h ->
mass vector``, a step-dependent mass held per step size in the cache like a factorisation:
with ``mu = 1/sinc^2(omega h/2)`` for unit modal masses the scheme becomes Gautschi's
trigonometric one, ``q_{n+1} - 2 cos(omega h) q_n + q_{n-1} = 2 (1 - cos(omega h))/omega^2
f_n`` (exact for each mode's own stiffness, see :mod:`structural.modal`), and the
kinetic energy uses that mass, so the energy identity above holds unchanged.
See docs/physics.md for where each model uses it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import kernels
from .stepcache import StepCache, factorise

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


class _Diagonal:
    """Solver of a diagonal ``A = diag(d)`` (elementwise, no factorisation), with the mass
    ``A`` was built from (a step-dependent mass is only known per step size)."""

    def __init__(self, d: np.ndarray, mass: np.ndarray):
        self.inverse = 1.0 / d
        self.mass = mass

    def solve(self, x: np.ndarray) -> np.ndarray:
        return self.inverse * x


class CentralDifference:
    """State and step of ``M a + C v + K w = f`` (see the module docstring for the scheme).

    ``M``, ``K``: square (sparse or dense) matrices, or vectors for a diagonal system;
    ``M`` may also be a function ``h -> mass vector`` (a step-dependent diagonal mass, built
    once per step size in the cache).  ``c``: ``None`` (undamped), a vector (diagonal
    dashpots) or a matrix (not with a diagonal mass).  ``shape`` is the state's shape,
    ``(n,)`` or ``(n, m)``.  Attributes after each :meth:`step`: ``w`` (w_{n+1}), ``w_prev``
    (w_n), ``v_half`` (v_{n+1/2}), ``v_half_prev``, ``Kw`` (K w_{n+1}), ``h_last``,
    ``steps``; with energies ``E_kin``, ``E_strain``, ``W_ext``, ``W_damp``, ``dw``.  Arrays
    are rebound, never mutated, so a caller may keep references (views) to a previous state.

    ``kernel``: step by the compiled kernels of :mod:`structural.kernels` (band matrices of
    half-bandwidth <= 2 with diagonal or no dashpots, and diagonal systems); default: when
    numba is installed.  The numpy path gives the same steps to round-off (docs/performance.md).
    """

    #: largest half-bandwidth of M and K for which the compiled band kernel is used
    KERNEL_BANDWIDTH = kernels.P

    def __init__(self, M: Any, K: Any, c: Any = None, *, shape: tuple[int, ...] | None = None,
                 energies: bool = True, rtol: float = 1e-9, kernel: bool | None = None):
        self._mass_of_step = M if callable(M) else None
        self.diagonal = callable(M) or np.ndim(M) == 1
        n = K.shape[0]
        if self.diagonal:
            if (not callable(M) and M.shape != (n,)) or K.shape not in ((n,), (n, n)):
                raise ValueError(f"CentralDifference: diagonal mass {getattr(M, 'shape', 'function')} and K {K.shape} "
                                 f"must be of one size")
        elif M.shape != (n, n) or K.shape != (n, n):
            raise ValueError(f"CentralDifference: M {M.shape} and K {K.shape} must be square and of one size")
        self.M, self.K = M, K
        self.n = n
        self.shape = (n,) if shape is None else tuple(shape)
        if self.shape[0] != n or len(self.shape) > 2:
            raise ValueError(f"CentralDifference: shape {self.shape!r}; expected ({n},) or ({n}, m)")
        col = (lambda x: x) if len(self.shape) == 1 else (lambda x: x[:, None])
        self._col = col
        if K.ndim == 1:
            k_vec = col(np.asarray(K, float))
            self._K_apply = k_vec.__mul__
        else:
            self._K_apply = K.__matmul__
        if c is None:
            self._c_vec = None
            self._C = None
        elif sp.issparse(c) or (isinstance(c, np.ndarray) and c.ndim == 2):
            if self.diagonal:
                raise ValueError("CentralDifference: a diagonal mass takes diagonal dashpots (a vector) or none")
            self._c_vec, self._C = None, c
        else:
            cv = np.asarray(c, float)
            if cv.shape != (n,):
                raise ValueError(f"CentralDifference: dashpot vector of shape {cv.shape}; expected ({n},)")
            self._c_vec = col(cv)
            self._C = None
        self.energies = energies
        self._undamped = self._c_vec is None and self._C is None
        self._m_solver: Any = None
        # a step-dependent mass makes even the undamped solver depend on h
        self._per_step = not self._undamped or self._mass_of_step is not None
        self._cache: StepCache[Any] = StepCache(self._factorise, rtol=rtol)
        self._band: tuple[Any, ...] | None = None
        if kernel is None:
            kernel = kernels.NUMBA
        if kernel and not self.diagonal and self._C is None:
            p, pm = kernels.half_bandwidth(K), kernels.half_bandwidth(M)
            if max(p, pm) <= self.KERNEL_BANDWIDTH:
                c_k = np.zeros(0) if self._c_vec is None else np.ascontiguousarray(self._c_vec.ravel())
                self._band = (kernels.band(K), c_k if c_k.shape[0] else np.zeros(n), kernels.band(M))
                self._band_cache: StepCache[Any] = StepCache(self._band_factor, rtol=rtol)
        self.kernel = self._band is not None
        # diagonal systems (modal coordinates) step in one elementwise compiled call
        self._diag_kernel = bool(kernel) and self.diagonal and len(self.shape) == 1 and K.ndim == 1
        if self._diag_kernel:
            self._k_diag = np.ascontiguousarray(K, float)
            self._c_diag = np.zeros(n) if self._c_vec is None else np.ascontiguousarray(self._c_vec.ravel())
        self._tmp = np.empty(self.shape)
        self.reset()

    # ------------------------------------------------------------------ set-up
    def _damp(self, v: np.ndarray) -> np.ndarray | float:
        if self._c_vec is not None:
            return self._c_vec * v
        if self._C is not None:
            return self._C @ v
        return 0.0

    def _diagonal_mass(self, h: float) -> np.ndarray:
        return np.asarray(self._mass_of_step(h) if self._mass_of_step is not None else self.M, float)

    def _factorise(self, h: float) -> Any:
        if self.diagonal:
            m = self._diagonal_mass(h)
            d = m if self._c_vec is None else m + 0.5 * h * self._c_vec.ravel()
            return _Diagonal(self._col(d), self._col(m))
        if self._c_vec is not None:
            c = self._c_vec.ravel()
            A = self.M + (sp.diags(0.5 * h * c) if sp.issparse(self.M) else np.diag(0.5 * h * c))
        elif self._C is not None:
            A = self.M + 0.5 * h * self._C
        else:
            A = self.M
        return factorise(A)

    def _band_factor(self, h: float) -> np.ndarray:
        Kb, c, Mb = self._band
        A = sp.csr_matrix(self.M) + sp.diags(0.5 * h * c)
        return kernels.pack(Kb, *kernels.cholesky_band(A), c, Mb)

    def kernel_constants(self, h: float) -> np.ndarray:
        """The packed constants (:func:`structural.kernels.pack`) of the band kernel for step
        ``h`` (undamped: one set for every ``h``)."""
        return self._band_cache.get(0.0 if self._undamped else h)

    def solver(self, h: float) -> Any:
        """The (cached) solver of ``M + h/2 C`` for step ``h`` (undamped: of ``M``, built once)."""
        if not self._per_step:
            if self._m_solver is None:
                self._m_solver = self._factorise(0.0)
            return self._m_solver
        return self._cache.get(h)

    def _mass_apply(self, v: np.ndarray, h: float | None) -> np.ndarray:
        """``M v`` with the mass of step ``h`` (a diagonal step-dependent mass: of the cache)."""
        if self.diagonal:
            return self.solver(0.0 if h is None else h).mass * v
        return self.M @ v

    @property
    def factorisations(self) -> int:
        """How many times ``M + h/2 C`` (or ``M``) has been factorised (for the numpy solver or
        for the band kernel)."""
        band = self._band_cache.builds if self._band is not None else 0
        return self._cache.builds + band + (self._m_solver is not None)

    def reset(self, w0: np.ndarray | None = None, v0: np.ndarray | None = None) -> None:
        """State ``w0`` (default zero); at rest (``v_{-1/2} = 0``) or, with ``v0``, moving at ``v0``."""
        self.w = np.zeros(self.shape) if w0 is None else np.array(w0, float).reshape(self.shape)
        self.w_prev = self.w
        self.v_half = np.zeros(self.shape)
        self.v_half_prev = self.v_half
        self.v0 = None if v0 is None else np.array(v0, float).reshape(self.shape)
        self.Kw = self._K_apply(self.w)
        self.h_last: float | None = None
        self.steps = 0
        self.W_ext = 0.0
        self.W_damp = 0.0
        self.dw = np.zeros(self.shape)
        self.E_kin = 0.0 if self.v0 is None else 0.5 * float(np.vdot(self.v0, self._mass_apply(self.v0, None)))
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
        if self._diag_kernel and a is None and self.v0 is None:
            S = self.solver(h)
            out = np.empty((4,) + self.shape)
            e = kernels.cd_step_diag(h, np.ascontiguousarray(f, float), self.w, self.w_prev, self.v_half, self.Kw,
                                     self._k_diag, S.inverse, self._c_diag, S.mass, self.energies, out)
            self.advance(h, out, e)
            return
        if self._band is not None:
            if a is None and self.v0 is None:
                self._kernel_step(h, f)
                return
            if a is not None and self._undamped and len(self.shape) == 1:
                self._kernel_kick(h, f, a)
                return
        if a is None or self._per_step:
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
        Kw_new = self._K_apply(w_new)
        if self.energies:
            vbar = 0.5 * (v_new + v_old)
            dw = 0.5 * (w_new - self.w_prev)
            self.dw = dw
            self.W_ext += float(np.vdot(f, dw))
            if not self._undamped:
                self.W_damp += h * float(np.vdot(vbar, self._damp(vbar)))
            self.E_kin = 0.5 * float(np.vdot(v_new, self._mass_apply(v_new, h)))
            self.E_strain = 0.5 * float(np.vdot(self.w, Kw_new))
        self.w_prev, self.w, self.Kw = self.w, w_new, Kw_new
        self.v_half_prev, self.v_half = v_old, v_new
        self.h_last = h
        self.steps += 1

    def _kernel_step(self, h: float, f: np.ndarray) -> None:
        """:meth:`step` by the compiled band kernel (the same arithmetic in one pass)."""
        out = np.empty((4,) + self.shape)
        e = kernels.cd_step_any(h, np.ascontiguousarray(f, float), self.w, self.w_prev, self.v_half,
                                self._band_cache.get(h), self.energies, out, self._tmp)
        self.advance(h, out, e)

    def _kernel_kick(self, h: float, f: np.ndarray, a: np.ndarray) -> None:
        """:meth:`step` of an undamped system with the acceleration given, by the band kernel."""
        out = np.empty((4,) + self.shape)
        if self.v0 is None:
            v_old = self.v_half
            kernels.cd_kick(h, h, a, self.w, v_old, self.kernel_constants(h), out)
        else:  # first step from a given velocity: half a kick
            kernels.cd_kick(0.5 * h, h, a, self.w, self.v0, self.kernel_constants(h), out)
            v_old = self.v0 - (0.5 * h) * a
            self.v0 = None
        w_new, v_new, Kw_new, _ = out
        if self.energies:  # undamped: no dashpot work
            dw = 0.5 * (w_new - self.w_prev)
            self.dw = dw
            self.W_ext += float(np.vdot(f, dw))
            self.E_kin = 0.5 * float(np.vdot(v_new, self.M @ v_new))
            self.E_strain = 0.5 * float(np.vdot(self.w, Kw_new))
        self.w_prev, self.w, self.Kw = self.w, w_new, Kw_new
        self.v_half_prev, self.v_half = v_old, v_new
        self.h_last = h
        self.steps += 1

    def advance(self, h: float, out: np.ndarray, energies: tuple[float, ...]) -> None:
        """Take the step a band kernel computed: ``out`` = (w_new, v_new, Kw_new, dw) and
        ``energies`` = (E_kin, E_strain, dW_ext, dW_damp) (ignored without energies)."""
        w_new, v_new, Kw_new, dw = out
        if self.energies:
            self.dw = dw
            self.E_kin, self.E_strain = energies[0], energies[1]
            self.W_ext += energies[2]
            self.W_damp += energies[3]
        self.w_prev, self.w, self.Kw = self.w, w_new, Kw_new
        self.v_half_prev, self.v_half = self.v_half, v_new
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
        if a is not None and not self._per_step:
            return self.v_half + (0.5 * h) * a
        if f is None:
            return 1.5 * self.v_half - 0.5 * self.v_half_prev
        return self.v_half + (0.5 * h) * self.increment(h, f)

    def velocity_of(self, rows: Any) -> np.ndarray:
        """:meth:`velocity` without loads, for the given rows only (no full-size temporaries)."""
        if self.steps == 0:
            return self.velocity()[rows]
        return 1.5 * self.v_half[rows] - 0.5 * self.v_half_prev[rows]

    def increment(self, h: float, f: np.ndarray) -> np.ndarray:
        """``(v_{n+1/2} - v_{n-1/2}) / h`` that :meth:`step` ``(h, f)`` takes from the current
        state: the scheme's acceleration at t_n, ``(M + h/2 C)^-1 (f - K w_n - C v_{n-1/2})``."""
        return self.solver(h).solve(self._rhs(f, self.v_half))

    def acceleration(self, f: np.ndarray) -> np.ndarray:
        """``M^-1 (f - K w_n - C v_n)`` at the current state, ``v_n`` from :meth:`velocity`
        (a step-dependent mass: that of the last step; with the band kernel: its factor)."""
        if self._band is not None and self._undamped:
            a = np.empty(self.shape)
            kernels.band_solve(self.kernel_constants(0.0), np.ascontiguousarray(f - self.Kw).ravel(), a.ravel())
            return a
        if self._per_step and self._mass_of_step is not None:
            S = _Diagonal(self.solver(self.h_last or 0.0).mass, None)
        else:
            if self._m_solver is None:
                self._m_solver = factorise(self.M) if not self.diagonal else _Diagonal(self._col(self._diagonal_mass(0.0)), None)
            S = self._m_solver
        if self._undamped:
            return S.solve(f - self.Kw)
        return S.solve(f - self.Kw - self._damp(self.velocity()))

    # ------------------------------------------------------------------ state
    _STATE = ("w", "w_prev", "v_half", "v_half_prev", "v0", "Kw", "h_last", "steps", "W_ext", "W_damp", "dw",
              "E_kin", "E_strain")

    def get_state(self) -> dict[str, Any]:
        """A copy of the state (no matrices)."""
        return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k in self._STATE for v in (getattr(self, k),)}

    def set_state(self, state: dict[str, Any]) -> None:
        for k, v in state.items():
            setattr(self, k, v.copy() if isinstance(v, np.ndarray) else v)
