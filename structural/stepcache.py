"""Per-step-size caches: one factorisation per step size, reused for sizes equal to round-off.

A co-simulation master or an FMI host passes the step size on every call, and two values
that mean the same step can differ in their last bits (``t_end / n`` against a literal, or
``(n + 1) h - n h``).  :class:`StepCache` keys what it builds on the step size and hands
back the entry of any size within ``rtol`` (relative) of a cached one, so those callers do
not refactorise.  :func:`factorise` is the solver such an entry usually holds.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["StepCache", "Solver", "factorise", "DENSE_LIMIT"]

T = TypeVar("T")

#: below this many unknowns a dense inverse (one matrix product per solve) beats a sparse LU
DENSE_LIMIT = 700


class Solver:
    """``x -> A^{-1} x`` for one symmetric positive definite ``A`` (vector or (n, m) block)."""

    def __init__(self, A: sp.spmatrix | np.ndarray, dense_limit: int = DENSE_LIMIT):
        n = A.shape[0]
        self.n = n
        if n <= dense_limit:
            dense = A.toarray() if sp.issparse(A) else np.asarray(A, float)
            self.inverse: np.ndarray | None = sla.inv(dense)
            self.solve: Callable[[np.ndarray], np.ndarray] = self.inverse.__matmul__
        else:
            self.inverse = None
            self._lu = spla.splu(sp.csc_matrix(A))
            self.solve = self._lu.solve


def factorise(A: sp.spmatrix | np.ndarray, dense_limit: int = DENSE_LIMIT) -> Solver:
    """A :class:`Solver` for ``A``: a dense inverse up to ``dense_limit`` unknowns, else sparse LU."""
    return Solver(A, dense_limit)


class StepCache(Generic[T]):
    """``build(h)`` results keyed by step size; sizes within ``rtol`` of a cached one share it.

    Holds at most ``size`` entries (least recently built dropped first): a fixed-step run
    needs one, a multi-rate host alternating two sizes needs two.
    """

    def __init__(self, build: Callable[[float], T], rtol: float = 1e-9, size: int = 1):
        if not (rtol >= 0 and size >= 1):
            raise ValueError(f"StepCache: rtol = {rtol!r}, size = {size!r}; expected rtol >= 0 and size >= 1")
        self._build = build
        self.rtol = rtol
        self.size = size
        self._entries: list[tuple[float, T]] = []
        self.builds = 0

    def get(self, h: float) -> T:
        """The entry for step ``h`` (built on first use)."""
        for h0, entry in self._entries:
            if abs(h - h0) <= self.rtol * abs(h0):
                return entry
        entry = self._build(h)
        self.builds += 1
        self._entries.append((h, entry))
        if len(self._entries) > self.size:
            self._entries.pop(0)
        return entry

    def clear(self) -> None:
        self._entries.clear()
