"""Co-simulation algorithms: how the components advance from t_n to t_{n+1}.

An algorithm is bound once to a :class:`~cosim.plan.Plan` and then asked, at every macro
step n, to ``step(n, t_n)``: the master has already propagated the outputs at t_n and
shown them to the observers.  Two are provided:

* :class:`Jacobi` (default): every component due at n steps from the same inputs at t_n.
* :class:`GaussSeidel`: components step one after the other in the order they were
  added; before each step the outputs are propagated again, so a component sees the
  t_{n+1} outputs of those stepped before it (and a slow component's extrapolated line
  evaluated at t_{n+1} once it has had its turn).

A component added with rate m steps at n = 0, m, 2m, ... with step m*h.  A component's
:class:`~cosim.errors.StopRequested` does not interrupt the sweep: the others complete the
macro step, then the request is re-raised (with ``component`` set) for the master to end
the run cleanly.  Another algorithm (e.g. an iterative one) implements the same two
methods and is passed as ``System.run(..., scheme=MyAlgorithm())``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from .errors import ParameterError, StopRequested
from .plan import Plan

__all__ = ["Algorithm", "Jacobi", "GaussSeidel", "ALGORITHMS", "make_algorithm"]


class Algorithm(Protocol):
    """What the master needs of an algorithm."""

    name: str

    def bind(self, plan: Plan, step: float, propagate: Callable[[], None], current: list[str]) -> None:
        """Called once before initialisation.  ``current[0]`` must name the component being
        called at any moment (``"(master)"`` otherwise): errors are blamed on it."""

    def step(self, n: int, t: float) -> None:
        """Advance every component due at macro step n from t_n = t; on return the components
        are at t_{n+1} (slow ones ahead) and the plan's extrapolators updated."""


def _note_stop(first: StopRequested | None, exc: StopRequested, name: str) -> StopRequested:
    exc.component = name  # type: ignore[attr-defined]
    return first if first is not None else exc


class Jacobi:
    """Every component due at n steps from the inputs at t_n."""

    name = "jacobi"

    def bind(self, plan: Plan, step: float, propagate: Callable[[], None], current: list[str]) -> None:
        self.h = step
        self.steppers = plan.steppers
        self.after = plan.after_step
        self.current = current

    def step(self, n: int, t: float) -> None:
        h, cur, after = self.h, self.current, self.after
        stop: StopRequested | None = None
        for name, do_step, rate in self.steppers:
            if rate == 1:
                cur[0] = name
                try:
                    do_step(t, h)
                except StopRequested as exc:
                    stop = _note_stop(stop, exc, name)
            elif n % rate == 0:
                cur[0] = name
                try:
                    do_step(t, h * rate)
                except StopRequested as exc:
                    stop = _note_stop(stop, exc, name)
                if name in after:
                    after[name](n + rate)
        cur[0] = "(master)"
        if stop is not None:
            raise stop


class GaussSeidel(Jacobi):
    """Components step in turn, each after a fresh propagation of the outputs."""

    name = "gauss-seidel"

    def bind(self, plan: Plan, step: float, propagate: Callable[[], None], current: list[str]) -> None:
        super().bind(plan, step, propagate, current)
        self.leads = plan.extrapolators
        self.propagate = propagate

    def step(self, n: int, t: float) -> None:
        h, cur, after, leads, propagate = self.h, self.current, self.after, self.leads, self.propagate
        stop: StopRequested | None = None
        try:
            for name, do_step, rate in self.steppers:
                if rate == 1 or n % rate == 0:
                    cur[0] = name
                    propagate()
                    try:
                        do_step(t, h * rate)
                    except StopRequested as exc:
                        stop = _note_stop(stop, exc, name)
                    if rate > 1 and name in after:
                        after[name](n + rate)
                if name in leads:
                    leads[name].lead = 1
        finally:
            # the outputs the master propagates at t_{n+1} are the plain ones again
            for ex in leads.values():
                ex.lead = 0
        cur[0] = "(master)"
        if stop is not None:
            raise stop


ALGORITHMS: dict[str, type] = {"jacobi": Jacobi, "gauss-seidel": GaussSeidel}


def make_algorithm(scheme: "str | Algorithm", where: str) -> "Algorithm":
    """An algorithm from its name (``"jacobi"``, ``"gauss-seidel"``) or an instance."""
    if isinstance(scheme, str):
        if scheme not in ALGORITHMS:
            raise ParameterError(f"{where}: scheme={scheme!r}; use one of {', '.join(ALGORITHMS)}")
        return ALGORITHMS[scheme]()
    if callable(getattr(scheme, "bind", None)) and callable(getattr(scheme, "step", None)):
        return scheme
    raise ParameterError(f"{where}: scheme={scheme!r}; use one of {', '.join(ALGORITHMS)} or an Algorithm "
                         "(an object with bind() and step())")
