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
the run cleanly.  Another algorithm implements the same two methods (and, if it needs the
components, ``attach``) and is passed as ``System.run(..., scheme=MyAlgorithm())``.

Two options, off by default (``Jacobi(rollback=..., iteration=...)``, the same for
:class:`GaussSeidel`); with both off the step is the plain sweep above:

* **Step rejection** (``rollback=Rollback()``): before each macro step every component's
  state is saved (``get_state``, refreshed in place with ``update_state``: for FMUs
  fmi2GetFMUstate / fmi3GetFMUState).  If a component refuses the step
  (:class:`~cosim.errors.StepRejected`, an FMU's Discard) or, after it, reports
  ``step_error() > 1``, every component is restored (``set_state``) and the step is
  retaken as two halves, each of which may be halved again, up to ``max_halvings`` times
  (with iterative coupling on as well, a step whose iteration does not converge is
  retaken in halves too).
  Substep times come from integer counters, ``t = t0 + n h + k (h / 2^d)``; the next macro
  step is again on the nominal grid.  Outputs are propagated between substeps, and the
  observers see the macro points only.
* **Iterative coupling** (``iteration=InterfaceIteration(...)``): each step is repeated
  until the connected inputs used during the step equal the outputs they receive at its
  end, ``x = G(x)``, where one sweep ``G`` restores every state, sets the inputs to ``x``,
  steps every component and propagates (:func:`cosim.coupling.iterate`: Newton with a
  forward-difference Jacobian, or fixed point with relaxation; tolerance and iteration
  limit from the :class:`~cosim.coupling.InterfaceIteration`).  This makes the coupling
  implicit: a stiff connection split between components (an algebraic loop within the
  step) behaves as if the components were one.  Within a sweep the inputs stay at the
  iterate, so Jacobi and Gauss-Seidel converge to the same step.

Both need ``get_state``/``set_state`` of every component (refused, naming those that
cannot, e.g. FMUs without canGetAndSetFMUstate) and every component at rate 1.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol

import attrs
import numpy as np

from .component import Component
from .coupling import Interface, InterfaceIteration, iterate
from .errors import ConvergenceError, ParameterError, StepRejected, StopRequested
from .plan import Plan

__all__ = ["Algorithm", "Jacobi", "GaussSeidel", "Rollback", "ALGORITHMS", "make_algorithm"]


def _max_halvings(inst: Any, attr: Any, value: Any) -> None:
    if not (isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= 50):
        raise ParameterError(f"Rollback: max_halvings={value!r}; use a whole number from 1 to 50")


@attrs.frozen
class Rollback:
    """Step rejection: a rejected step is retaken as halves, at most ``max_halvings`` deep
    (the smallest substep is h / 2**max_halvings); deeper, the rejection is fatal."""

    max_halvings: int = attrs.field(default=10, validator=_max_halvings)


class Algorithm(Protocol):
    """What the master needs of an algorithm."""

    name: str

    def bind(self, plan: Plan, step: float, propagate: Callable[[], None], current: list[str]) -> None:
        """Called once before initialisation.  ``current[0]`` must name the component being
        called at any moment (``"(master)"`` otherwise): errors are blamed on it."""

    def step(self, n: int, t: float) -> None:
        """Advance every component due at macro step n from t_n = t; on return the components
        are at t_{n+1} (slow ones ahead) and the plan's extrapolators updated."""

    # optional: ``attach(components, connections)``, called once right after ``bind`` with
    # the set-up components (what state restoring or an interface iteration needs), and
    # ``stats() -> dict``, stored in the run's metadata as ``step_control`` when not empty


def _note_stop(first: StopRequested | None, exc: StopRequested, name: str) -> StopRequested:
    exc.component = name  # type: ignore[attr-defined]
    return first if first is not None else exc


class Jacobi:
    """Every component due at n steps from the inputs at t_n (options: see the module doc)."""

    name = "jacobi"

    def __init__(self, *, rollback: Rollback | bool | None = None, iteration: InterfaceIteration | None = None):
        if rollback is True:
            rollback = Rollback()
        if not (rollback is None or rollback is False or isinstance(rollback, Rollback)):
            raise ParameterError(f"{type(self).__name__}: rollback={rollback!r}; use True, False or a Rollback")
        if not (iteration is None or isinstance(iteration, InterfaceIteration)):
            raise ParameterError(f"{type(self).__name__}: iteration={iteration!r}; use an InterfaceIteration")
        self.rollback: Rollback | None = rollback or None
        self.iteration = iteration
        #: step control counters, reported in the run's metadata (``step_control``)
        self.rejected: list[tuple[float, float, str]] = []  # (t, h, component) of each rejected (sub)step
        self.substeps = 0
        self.sweeps = 0
        self.max_iterations = 0

    def bind(self, plan: Plan, step: float, propagate: Callable[[], None], current: list[str]) -> None:
        self.h = step
        self.steppers = plan.steppers
        self.after = plan.after_step
        self.current = current
        self.propagate = propagate
        if self.rollback is not None or self.iteration is not None:
            self.step = self._controlled_step  # type: ignore[method-assign]

    def attach(self, components: dict[str, Component], connections: Sequence[Any]) -> None:
        """Called once after :meth:`bind` with the set-up components; checks what the options
        need (refused before any work is done) and precomputes their lists."""
        if self.rollback is None and self.iteration is None:
            return
        options = " and ".join(o for o, on in (("step rejection", self.rollback is not None),
                                               ("iterative coupling", self.iteration is not None)) if on)
        slow = [f"{name} (rate {rate})" for name, _, rate in self.steppers if rate != 1]
        if slow:
            raise ParameterError(f"{options} needs every component at rate 1; these are not: {', '.join(slow)}; "
                                 "add them with rate=1 or run without the option")
        cannot = [f"{name} ({_why_no_state(c)})" for name, c in components.items() if not c.can_get_state]
        if cannot:
            raise ParameterError(f"{options} restores every component's state, and these cannot get/set their "
                                 f"state: {', '.join(cannot)}; replace them (e.g. by the native component or an "
                                 "FMU with canGetAndSetFMUstate) or run without the option")
        self._comps = list(components.items())
        self._slots: list[Any] = [None] * len(self._comps)
        self._estimators = [(n, c) for n, c in self._comps if type(c).step_error is not Component.step_error]
        self._interface = Interface(components, connections) if self.iteration is not None else None
        self._floor: np.ndarray | None = None  # largest interface magnitudes so far, per unit

    def stats(self) -> dict[str, Any]:
        """What the options did (for the run's metadata); empty when both are off."""
        if self.rollback is None and self.iteration is None:
            return {}
        out: dict[str, Any] = {"rejected_steps": len(self.rejected), "substeps": self.substeps}
        if self.rejected:
            out["first_rejection"] = {"t": self.rejected[0][0], "h": self.rejected[0][1],
                                      "component": self.rejected[0][2]}
            out["smallest_step"] = min(h for _, h, _ in self.rejected) / 2
        if self.iteration is not None:
            out.update(iteration=self.iteration.method, sweeps=self.sweeps, max_iterations=self.max_iterations)
        return out

    # ------------------------------------------------------------------ options on
    def _controlled_step(self, n: int, t: float) -> None:
        try:
            self._span(t, 0, 0)
        finally:
            self.current[0] = "(master)"

    def _span(self, t: float, k: int, d: int, saved: bool = False) -> None:
        """Advance over the k-th of the 2**d parts of the macro step starting at t
        (``saved``: the components were just restored to the state saved at its start)."""
        dt = self.h * 0.5 ** d
        ts = t + k * dt  # t = t0 + n h from the master's counter; k dt is exact (dt = h / 2^d)
        if not saved:
            self._save()
        try:
            self._attempt(ts, dt)
            self.substeps += 1
            return
        except StepRejected as exc:
            if self.rollback is None:
                raise
            if d >= self.rollback.max_halvings:
                raise StepRejected(exc.component, f"{exc.message}; still rejected after {d} halvings of the "
                                   f"step (h = {dt:.6g} s); raise Rollback(max_halvings=...) or use a smaller "
                                   "step", time=ts, log=exc.log) from exc
            self.rejected.append((ts, dt, exc.component))
        self._restore()
        self._span(t, 2 * k, d + 1, saved=True)
        self.current[0] = "(master)"
        self.propagate()
        self._span(t, 2 * k + 1, d + 1)

    def _attempt(self, t: float, h: float) -> None:
        if self._interface is None:
            self._sweep(t, h, self._between)
        else:
            interface, propagate = self._interface, self.propagate

            def response(x: Any) -> Any:
                self._restore()
                interface.set(x)
                # the inputs stay at the iterate during the sweep (no Gauss-Seidel
                # propagation in between): the converged step is the same for both
                self._sweep(t, h, None)
                self.sweeps += 1
                self.current[0] = "(master)"
                propagate()
                return interface.get()

            x0 = interface.get()
            self._floor = interface.scales(x0) if self._floor is None else np.maximum(self._floor, interface.scales(x0))
            try:
                x, n_iter = iterate(response, x0, self.iteration, interface,
                                    f"step iteration from t = {t:.9g} s (h = {h:.6g} s)", floor=self._floor)
            except ConvergenceError as exc:
                if self.rollback is None:
                    raise
                # with step rejection, a step that does not converge is retaken smaller
                raise StepRejected(exc.component, exc.message, time=t) from exc
            self.max_iterations = max(self.max_iterations, n_iter)
        if self.rollback is not None:
            for name, comp in self._estimators:
                self.current[0] = name
                err = float(comp.step_error())
                if not err <= 1.0:
                    raise StepRejected(name, f"error estimate {err:.3g} (> 1) for the step from t = {t:.9g} s "
                                       f"by h = {h:.6g} s", time=t)

    #: called before each component's step in a controlled sweep (Gauss-Seidel: propagate)
    _between: Callable[[], None] | None = None

    def _sweep(self, t: float, h: float, between: Callable[[], None] | None) -> None:
        cur = self.current
        stop: StopRequested | None = None
        for name, do_step, _ in self.steppers:
            cur[0] = name
            if between is not None:
                between()
            try:
                do_step(t, h)
            except StopRequested as exc:
                stop = _note_stop(stop, exc, name)
        if stop is not None:
            raise stop

    def _save(self) -> None:
        cur, slots = self.current, self._slots
        for i, (name, comp) in enumerate(self._comps):
            cur[0] = name
            slots[i] = comp.get_state() if slots[i] is None else comp.update_state(slots[i])

    def _restore(self) -> None:
        cur = self.current
        for (name, comp), state in zip(self._comps, self._slots):
            cur[0] = name
            comp.set_state(state)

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
        self._between = propagate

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


def _why_no_state(comp: Component) -> str:
    md = getattr(comp, "model_description", None)
    if md is not None:
        return f"FMU {getattr(getattr(comp, 'path', None), 'name', '?')}: canGetAndSetFMUstate is false"
    return "can_get_state is false"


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
