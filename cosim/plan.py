"""The run plan: a System's graphs turned, once, into plain lists of bound callables.

:func:`compile_plan` walks the port graph in topological order and produces

* ``propagate``: the transfers (output getter -> input setter, batched per pair of
  components) and the ``evaluate`` calls of components with direct feedthrough, in an
  order such that every input at t_n sees outputs at t_n;
* ``steppers``: ``(name, do_step, rate)`` per component;
* the extrapolators of slow components (rate > 1, ``extrapolation="linear"``).

The step loop (:mod:`cosim.algorithm`) then runs on these lists alone.  The system is
read through its public attributes only (``components``, ``connections``, ``rates``,
``extrapolation``, ``port_graph``), so this module does not import :mod:`cosim.system`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import networkx as nx
import numpy as np

from .component import Component
from .ports import Causality, Port, VarType

__all__ = ["Clock", "Extrapolator", "Plan", "compile_plan"]


class Clock:
    """The macro-step counter n of the run (t_n = t0 + n*h), shared with the extrapolators."""

    __slots__ = ("n",)

    def __init__(self) -> None:
        self.n = 0


class Extrapolator:
    """Order-1 reconstruction of a slow component's state outputs between its steps.

    A component with rate m steps at n = k*m from t_n to t_{n+m}, so between its steps
    it is *ahead* of the others; the straight line through its last two outputs is then
    evaluated at the current t_n (interpolating inside the last interval).
    """

    def __init__(self, comp: Component, names: list[str], clock: Clock):
        self.raw = comp.make_getter(names)
        self.names = names
        self.clock = clock
        self.n_last = 0
        self.n_prev: int | None = None
        self.y_last = [np.asarray(v, float) for v in self.raw()]
        self.y_prev = self.y_last
        #: 1 under Gauss-Seidel once this component has had its turn in the current sweep:
        #: those stepped after it then see its outputs at t_{n+1}, as rate-1 components do
        self.lead = 0

    def update(self, n_now: int) -> None:
        self.y_prev, self.n_prev = self.y_last, self.n_last
        self.y_last, self.n_last = [np.asarray(v, float) for v in self.raw()], n_now

    def getter(self, names: Sequence[str]) -> Callable[[], list[Any]]:
        idx = [self.names.index(n) for n in names]

        def get() -> list[Any]:
            k = self.clock.n + self.lead
            if self.n_prev is None:  # initialisation, before the first update: live values
                vals = [np.asarray(v, float) for v in self.raw()]
            elif k == self.n_last:
                vals = self.y_last
            else:
                f = (k - self.n_last) / (self.n_last - self.n_prev)
                vals = [yl + (yl - yp) * f for yl, yp in zip(self.y_last, self.y_prev)]
            return [vals[i].copy() if vals[i].ndim else float(vals[i]) for i in idx]

        return get


class Plan:
    """Everything the loop needs, precomputed."""

    def __init__(self) -> None:
        self.propagate: list[Callable[[], None]] = []
        self.propagate_owner: list[str] = []
        self.steppers: list[tuple[str, Callable[[float, float], None], int]] = []
        self.after_step: dict[str, Callable[[int], None]] = {}
        self.extrapolators: dict[str, Extrapolator] = {}

    def propagator(self, current: list[str]) -> Callable[[], None]:
        """``propagate()`` running every transfer and evaluation in order; on failure it sets
        ``current[0]`` to the component that owns the failing operation (for the error)."""
        ops, owners = self.propagate, self.propagate_owner

        def propagate() -> None:
            for i, op in enumerate(ops):
                try:
                    op()
                except Exception:
                    current[0] = owners[i]
                    raise

        return propagate


def compile_plan(system: Any, clock: Clock) -> Plan:
    comps = system.components
    ports = {n: c.ports for n, c in comps.items()}
    g = system.port_graph(ports)
    plan = Plan()

    extrapolators: dict[str, Extrapolator] = {}
    for name, comp in comps.items():
        if system.rates[name] > 1 and system.extrapolation[name] == "linear":
            names = sorted(
                {
                    c.source.port
                    for c in system.connections
                    if c.source.component == name
                    and ports[name][c.source.port].is_state_output
                    and ports[name][c.source.port].type is VarType.REAL
                }
            )
            if names:
                extrapolators[name] = Extrapolator(comp, names, clock)
                plan.after_step[name] = extrapolators[name].update
    plan.extrapolators = extrapolators

    by_source: dict[tuple[str, str], list] = {}
    for conn in system.connections:
        by_source.setdefault((conn.source.component, conn.source.port), []).append(conn)

    order = list(nx.lexicographical_topological_sort(g, key=lambda node: (node[1], node[0], node[2])))
    evaluates = {n: type(c).evaluate is not Component.evaluate for n, c in comps.items()}
    dirty_inputs: dict[str, set[str]] = {n: set(p for p, q in ports[n].items() if q.causality is Causality.INPUT)
                                         for n in comps}
    evaluated: set[str] = set()
    pending: list[tuple[str, str, Any]] = []  # (src comp, dst comp, conn) for batching

    def flush() -> None:
        # batch consecutive whole-port transfers between the same pair of components
        i = 0
        while i < len(pending):
            src, dst = pending[i][0], pending[i][1]
            j = i
            while j < len(pending) and pending[j][0] == src and pending[j][1] == dst:
                j += 1
            group = [c for _, _, c in pending[i:j]]
            plan.propagate.extend(_transfers(comps, ports, group, extrapolators, system))
            plan.propagate_owner.extend([dst] * (len(plan.propagate) - len(plan.propagate_owner)))
            i = j
        pending.clear()

    for kind, comp, pname in order:
        if kind != "out":
            continue
        port = ports[comp][pname]
        deps = [n for n, p in ports[comp].items() if p.causality is Causality.INPUT] if port.depends_on is None else port.depends_on
        # depends_on=None ("unknown") needs an evaluate even when the component has no inputs
        needs = bool(deps) or port.depends_on is None
        if evaluates[comp] and needs and (comp not in evaluated or dirty_inputs[comp] & set(deps)):
            flush()
            plan.propagate.append(comps[comp].evaluate)
            plan.propagate_owner.append(comp)
            evaluated.add(comp)
            dirty_inputs[comp] = set()
        for conn in by_source.get((comp, pname), []):
            pending.append((comp, conn.target.component, conn))
            dirty_inputs[conn.target.component].add(conn.target.port)
    flush()
    # components with feedthrough outputs that nothing read still get evaluated (recording)
    for comp in comps:
        if evaluates[comp] and (comp not in evaluated or dirty_inputs[comp]):
            plan.propagate.append(comps[comp].evaluate)
            plan.propagate_owner.append(comp)

    for name, comp in comps.items():
        plan.steppers.append((name, comp.do_step, system.rates[name]))
    return plan


def _transfers(
    comps: dict[str, Component],
    ports: dict[str, dict[str, Port]],
    group: list,
    extrapolators: dict[str, Extrapolator],
    system: Any,
) -> list[Callable[[], None]]:
    src_name = group[0].source.component
    dst_name = group[0].target.component
    src, dst = comps[src_name], comps[dst_name]
    ex = extrapolators.get(src_name)

    def getter(names: list[str]) -> Callable[[], list[Any]]:
        if ex is not None and all(n in ex.names for n in names):
            return ex.getter(names)
        return src.make_getter(names)

    plain = [c for c in group if c.source.index is None and c.target.index is None]
    ops: list[Callable[[], None]] = []
    # extrapolated and raw outputs in separate batches (a mixed batch would read all raw)
    batches = [plain] if ex is None else [[c for c in plain if c.source.port in ex.names],
                                          [c for c in plain if c.source.port not in ex.names]]
    for batch in batches:
        if not batch:
            continue
        get = getter([c.source.port for c in batch])
        put = dst.make_setter([c.target.port for c in batch])
        ops.append(lambda get=get, put=put: put(get()))
    for c in group:
        if c.source.index is None and c.target.index is None:
            continue
        get = getter([c.source.port])
        si = c.source.index
        if c.target.index is None:
            put = dst.make_setter([c.target.port])
            ops.append(lambda get=get, put=put, si=si: put([get()[0].reshape(-1)[si]]))
        else:
            put_el = _element_setter(dst, c.target.port, c.target.index)
            if si is None:
                ops.append(lambda get=get, put_el=put_el: put_el(get()[0]))
            else:
                ops.append(lambda get=get, put_el=put_el, si=si: put_el(get()[0].reshape(-1)[si]))
    return ops


def _element_setter(comp: Component, name: str, index: int) -> Callable[[Any], None]:
    custom = getattr(comp, "make_element_setter", None)
    if custom is not None:
        return custom(name, index)
    return lambda v: getattr(comp, name).reshape(-1).__setitem__(index, float(v))
