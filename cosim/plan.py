"""The run plan: a System's graphs turned, once, into plain lists of bound callables.

:func:`compile_plan` walks the port graph in topological order and produces

* ``propagate``: the transfers (output getter -> input setter, batched per pair of
  components) and the ``evaluate`` calls of components with direct feedthrough, in an
  order such that every input at t_n sees outputs at t_n;
* per transfer, when both ends are native components (the base class's getters and
  setters), a *direct* form: Real ports whose declared shapes (and buffers after setup)
  agree are copied attribute to attribute (arrays in place into the target's own input
  buffer, so an input never aliases a source's output; scalars through ``float``), with
  no per-step shape check.  Attributes are looked up at every call, so a component may
  rebind an output to another buffer between steps.  Everything else (FMUs, element
  connections, extrapolated outputs, Integer/Boolean ports, overridden getters or
  setters) goes through ``make_getter``/``make_setter``;
* ``steppers``: ``(name, do_step, rate)`` per component;
* the extrapolators of slow components (rate > 1, ``extrapolation="linear"``).

The step loop (:mod:`cosim.algorithm`) then runs on these lists alone.  The system is
read through its public attributes only (``components``, ``connections``, ``rates``,
``extrapolation``, ``port_graph``), so this module does not import :mod:`cosim.system`.
"""

from __future__ import annotations

import keyword
import linecache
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


class Direct:
    """A transfer between two native components, copied attribute to attribute:
    ``pairs`` of (source port, target port, is_array), checked at plan time."""

    __slots__ = ("src", "dst", "pairs")

    def __init__(self, src: Component, dst: Component, pairs: list[tuple[str, str, bool]]):
        self.src, self.dst, self.pairs = src, dst, pairs

    def __call__(self) -> None:
        src, dst = self.src, self.dst
        for s, d, is_array in self.pairs:
            if is_array:
                getattr(dst, d)[...] = getattr(src, s)
            else:
                setattr(dst, d, float(getattr(src, s)))


class Plan:
    """Everything the loop needs, precomputed."""

    def __init__(self) -> None:
        #: the propagation, in order: callables (a :class:`Direct` is one too)
        self.propagate: list[Callable[[], None]] = []
        #: per operation, the component blamed when it fails (a transfer's target)
        self.propagate_owner: list[str] = []
        self.steppers: list[tuple[str, Callable[[float, float], None], int]] = []
        self.after_step: dict[str, Callable[[int], None]] = {}
        self.extrapolators: dict[str, Extrapolator] = {}

    def propagator(self, current: list[str]) -> Callable[[], None]:
        """``propagate()`` running every transfer and evaluation in order; on failure it sets
        ``current[0]`` to the component that owns the failing operation (for the error).

        The operations are compiled into the body of one function (a direct transfer as
        its attribute copies, any other operation as a call), so a propagation is one
        Python frame plus the components' own calls; a counter stored before each
        operation names the one that failed."""
        names: dict[str, Any] = {"current": current, "owners": list(self.propagate_owner)}
        objects: dict[int, str] = {}

        def ref(obj: Any, prefix: str) -> str:
            key = objects.get(id(obj))
            if key is None:
                key = objects[id(obj)] = f"{prefix}{len(objects)}"
                names[key] = obj
            return key

        body: list[str] = []
        for i, op in enumerate(self.propagate):
            if i:
                body.append(f"        k = {i}")
            if isinstance(op, Direct):
                s, d = ref(op.src, "c"), ref(op.dst, "c")
                for sp, dp, is_array in op.pairs:
                    body.append(f"        {d}.{dp}[...] = {s}.{sp}" if is_array else f"        {d}.{dp} = float({s}.{sp})")
            else:
                body.append(f"        {ref(op, 'f')}()")
        if not body:
            return lambda: None
        source = "\n".join(["def propagate():", "    k = 0", "    try:", *body, "    except Exception:",
                             "        current[0] = owners[k]", "        raise", ""])
        filename = f"<cosim propagate {id(self):x}>"
        # the source in linecache: a traceback through the propagation shows its lines
        linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
        exec(compile(source, filename, "exec"), names)  # noqa: S102 - our own generated code
        return names["propagate"]  # type: ignore[no-any-return]


def compile_plan(system: Any, clock: Clock, *, direct: bool = True) -> Plan:
    """The plan of ``system`` (set up: shapes are its current ones); ``direct=False`` sends
    every transfer through the components' getters and setters (the reference path)."""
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

    # among the ports ready at a moment, state outputs (and the transfers they drive) first and
    # feedthrough outputs last: a component's evaluate then tends to come once all its inputs
    # are set, instead of once for the first few and again for the rest
    order = list(nx.lexicographical_topological_sort(
        g, key=lambda node: (node[0] == "out" and g.in_degree(node) > 0, node[1], node[0], node[2])))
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
            plan.propagate.extend(_transfers(comps, ports, group, extrapolators, direct))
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
    # components with feedthrough outputs that nothing read still get evaluated (recording),
    # and again if an input set after their evaluation drives an output (an input that no
    # output depends on directly, e.g. one only a work integral reads in do_step, does not)
    for comp in comps:
        if not evaluates[comp]:
            continue
        feeds: set[str] = set()
        for p in ports[comp].values():
            if p.causality is Causality.OUTPUT:
                feeds.update(dirty_inputs[comp] if p.depends_on is None else p.depends_on)
        if comp not in evaluated or dirty_inputs[comp] & feeds:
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
    direct: bool,
) -> list[Callable[[], None]]:
    src_name = group[0].source.component
    dst_name = group[0].target.component
    src, dst = comps[src_name], comps[dst_name]
    ex = extrapolators.get(src_name)
    ops: list[Callable[[], None]] = []
    if direct and _native(src) and _native(dst):
        pairs, rest = [], []
        for c in group:
            kind = None if ex is not None and c.source.port in ex.names else _direct_kind(
                src, ports[src_name].get(c.source.port), dst, ports[dst_name].get(c.target.port), c)
            if kind is None:
                rest.append(c)
            else:
                pairs.append((c.source.port, c.target.port, kind))
        if pairs:
            ops.append(Direct(src, dst, pairs))
        group = rest

    def getter(names: list[str]) -> Callable[[], list[Any]]:
        if ex is not None and all(n in ex.names for n in names):
            return ex.getter(names)
        return src.make_getter(names)

    plain = [c for c in group if c.source.index is None and c.target.index is None]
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


def _native(comp: Component) -> bool:
    """Whether ``comp`` reads and writes its ports as plain attributes (the base class's
    getters and setters, not an FMU's or a wrapper's)."""
    return type(comp).make_getter is Component.make_getter and type(comp).make_setter is Component.make_setter


def _direct_kind(src: Component, sp: Port | None, dst: Component, dp: Port | None, conn: Any) -> bool | None:
    """True (array) or False (scalar) when the connection can be a direct copy: whole Real
    ports of the same declared shape, an output into an input, and for arrays the target's
    buffer after setup a writeable float array of that shape (the source's too, so a
    mismatch a broadcast would hide is caught here); None otherwise (the generic path)."""
    if sp is None or dp is None or conn.source.index is not None or conn.target.index is not None:
        return None
    if sp.type is not VarType.REAL or dp.type is not VarType.REAL or dp.causality is not Causality.INPUT:
        return None
    if tuple(sp.shape) != tuple(dp.shape) or not all(n.isidentifier() and not keyword.iskeyword(n)
                                                        for n in (sp.name, dp.name)):
        return None
    if not sp.shape:
        return False
    buf, out = getattr(dst, dp.name, None), getattr(src, sp.name, None)
    if not (isinstance(buf, np.ndarray) and buf.dtype == np.float64 and buf.shape == tuple(dp.shape)
            and buf.flags.writeable and isinstance(out, np.ndarray) and out.shape == buf.shape):
        return None
    if np.shares_memory(buf, out):  # an input must own its buffer
        return None
    return True


def _element_setter(comp: Component, name: str, index: int) -> Callable[[Any], None]:
    custom = getattr(comp, "make_element_setter", None)
    if custom is not None:
        return custom(name, index)
    return lambda v: getattr(comp, name).reshape(-1).__setitem__(index, float(v))
