"""Fixed-step master algorithm.

The System's graphs are turned, once, into plain lists of bound callables; the step loop
then runs on those lists alone.  Time is ``t_n = t0 + n*h`` from the integer counter n.

Jacobi scheme (default), at each communication point t_n:
  1. propagate: walk the port graph in topological order; a component whose output
     depends directly on inputs is evaluated once those inputs are set, then its outputs
     are copied to the inputs they drive.  Every input at t_n thus sees outputs at t_n.
  2. record (every k-th point), checking recorded values are finite;
  3. step every component due at n from t_n to t_n + m*h (m its rate).
Gauss-Seidel: components step one after the other; before each step the outputs are
propagated again, so a component sees the t_{n+1} outputs of those stepped before it.
Multi-rate: a component added with rate m steps at n = 0, m, 2m, ... with step m*h, from
the inputs at that point.  Having stepped ahead, its state outputs are seen by the others
either held at its latest value (order 0) or on the line through its last two values
evaluated at the current t_n (order 1; exact for ramps); under Gauss-Seidel the line is
evaluated at t_{n+1} for the components stepped after the slow one in the sweep.  What is
*recorded* for a slow component is its own latest value (its state at the end of its last
step, which may lie ahead of the time column); its feedthrough outputs are evaluated at
every macro step from that state and the current inputs.
"""

from __future__ import annotations

import fnmatch
import math
import sys
import time as _time
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import networkx as nx
import numpy as np

from .component import Component
from .errors import ComponentError, ParameterError
from .ports import Causality, Port, VarType
from .result import Result
from .system import StepSizeWarning, System, UnconnectedInputWarning

__all__ = ["run_system", "Plan", "compile_plan"]

SCHEMES = ("jacobi", "gauss-seidel")


class _Clock:
    __slots__ = ("n",)

    def __init__(self) -> None:
        self.n = 0


class _Extrapolator:
    """Order-1 reconstruction of a slow component's state outputs between its steps.

    A component with rate m steps at n = k*m from t_n to t_{n+m}, so between its steps
    it is *ahead* of the others; the straight line through its last two outputs is then
    evaluated at the current t_n (interpolating inside the last interval).
    """

    def __init__(self, comp: Component, names: list[str], clock: _Clock):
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
        self.extrapolators: dict[str, _Extrapolator] = {}


def compile_plan(system: System, clock: _Clock) -> Plan:
    comps = system.components
    ports = {n: c.ports for n, c in comps.items()}
    g = system.port_graph(ports)
    plan = Plan()

    extrapolators: dict[str, _Extrapolator] = {}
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
                extrapolators[name] = _Extrapolator(comp, names, clock)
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
    extrapolators: dict[str, _Extrapolator],
    system: System,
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


# ---------------------------------------------------------------------------- recording
class _Recorder:
    """Preallocated histories.  Scalars share one float matrix so a row is one numpy store
    and its finiteness one ``math.isfinite`` of a sum; arrays get their own buffers."""

    def __init__(self, system: System, patterns: Sequence[str] | None, n_rows: int, check_finite: bool):
        comps = system.components
        self.units: dict[str, str] = {}
        self.descriptions: dict[str, str] = {}
        self.check_finite = check_finite
        pats = list(patterns) if patterns is not None else None
        every = [
            f"{cn}.{pn}" for cn, c in comps.items() for pn, p in c.ports.items()
            if p.type is not VarType.STRING and p.causality is not Causality.PARAMETER
        ]
        unmatched = [p for p in pats or [] if not any(fnmatch.fnmatchcase(n, p) for n in every)]
        if unmatched:
            from .errors import WiringError

            raise WiringError(
                [
                    f"record pattern {p!r} matches no port that can be recorded (parameters are in "
                    f"metadata['parameters']); known ports include {', '.join(every[:10])}"
                    + (" ..." if len(every) > 10 else "")
                    for p in unmatched
                ]
            )
        self.scalar_names: list[str] = []
        self.scalar_types: list[VarType] = []
        self.array_names: list[str] = []
        self.arrays: list[np.ndarray] = []
        # per component: (getter, [(is_array, index into scalars or arrays)])
        self.plan: list[tuple[Callable[[], list[Any]], list[tuple[bool, int]], bool]] = []
        for cn, comp in comps.items():
            chosen: list[tuple[str, Port]] = []
            for pn, port in comp.ports.items():
                full = f"{cn}.{pn}"
                if port.type is VarType.STRING or port.causality is Causality.PARAMETER:
                    continue
                if pats is None:
                    take = port.causality is Causality.OUTPUT and not port.is_array
                else:
                    take = any(fnmatch.fnmatchcase(full, p) for p in pats)
                if take:
                    chosen.append((pn, port))
            if not chosen:
                continue
            slots: list[tuple[bool, int]] = []
            for pn, port in chosen:
                full = f"{cn}.{pn}"
                self.units[full] = port.unit
                self.descriptions[full] = port.description
                if port.is_array:
                    slots.append((True, len(self.arrays)))
                    self.array_names.append(full)
                    self.arrays.append(np.zeros((n_rows, *port.shape)))
                else:
                    slots.append((False, len(self.scalar_names)))
                    self.scalar_names.append(full)
                    self.scalar_types.append(port.type)
            all_scalar = not any(a for a, _ in slots)
            self.plan.append((comp.make_getter([pn for pn, _ in chosen]), slots, all_scalar))
        self.scalars = np.zeros((n_rows, len(self.scalar_names)))
        self.time = np.zeros(n_rows)
        self.rows = 0

    def record(self, t: float) -> str | None:
        """Store one row; return the name of the first non-finite port, if any."""
        row = self.rows
        self.time[row] = t
        buf: list[Any] = []
        arrays = self.arrays
        for get, slots, all_scalar in self.plan:
            values = get()
            if all_scalar:
                buf.extend(values)
            else:
                for (is_array, j), v in zip(slots, values):
                    if is_array:
                        arrays[j][row] = v
                    else:
                        buf.append(v)
        self.scalars[row] = buf
        self.rows += 1
        if self.check_finite:
            # plain sum: overflows to inf (then each value is checked) where fsum would raise
            if buf and not math.isfinite(sum(abs(float(v)) for v in buf)):
                for name, v in zip(self.scalar_names, buf):
                    if not math.isfinite(v):
                        return name
            for name, arr in zip(self.array_names, arrays):
                if not np.isfinite(arr[row]).all():
                    return name
        return None

    def result(self, metadata: dict[str, Any]) -> Result:
        n = self.rows
        data: dict[str, np.ndarray] = {}
        dtypes = {VarType.REAL: float, VarType.INTEGER: np.int64, VarType.BOOLEAN: bool}
        for j, (name, vtype) in enumerate(zip(self.scalar_names, self.scalar_types)):
            data[name] = self.scalars[:n, j].astype(dtypes[vtype])
        for name, arr in zip(self.array_names, self.arrays):
            data[name] = arr[:n].copy()
        return Result(self.time[:n].copy(), data, self.units, self.descriptions, metadata)


# ---------------------------------------------------------------------------- the run
def _versions() -> dict[str, str]:
    from importlib import metadata as md

    out = {"python": sys.version.split()[0]}
    for pkg in ("pilecosim", "numpy", "scipy", "fmpy", "networkx", "attrs", "pythonfmu", "pythonfmu3"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.generic,)):
        return value.item()
    if isinstance(value, (int, float, str, bool)) or value is None:
        return value
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return repr(value)


def _progress_bar(enabled: bool | None, total: int) -> Any:
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover
        return None
    return tqdm(total=total, unit="step", unit_scale=True, desc="cosim", leave=True)


def run_system(
    system: System,
    *,
    stop_time: float,
    step: float,
    start_time: float = 0.0,
    record: Sequence[str] | str | None = None,
    record_every: int = 1,
    scheme: str = "jacobi",
    progress: bool | None = None,
    output: str | None = None,
    check_finite: bool = True,
) -> Result:
    # ---------------------------------------------------------------- set-up checks
    if scheme not in SCHEMES:
        raise ParameterError(f"system {system.name!r}: scheme={scheme!r}; use one of {', '.join(SCHEMES)}")
    if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
        raise ParameterError(f"system {system.name!r}: step={step!r} s; use a finite step > 0")
    span = float(stop_time) - float(start_time)
    n_steps = round(span / step)
    if span <= 0 or abs(n_steps * step - span) > 1e-6 * step:
        raise ParameterError(
            f"system {system.name!r}: stop_time - start_time = {span!r} s is not a whole number of steps "
            f"h = {step!r} s ({span / step!r} steps); use stop_time = {start_time + max(n_steps, 1) * step!r} "
            f"or a step that divides {span!r}"
        )
    if not isinstance(record_every, int) or record_every < 1:
        raise ParameterError(f"system {system.name!r}: record_every={record_every!r}; use a whole number >= 1")
    if isinstance(record, str):
        record = [record]
    notes = system.validate()
    for note in notes:
        warnings.warn(note, UnconnectedInputWarning, stacklevel=3)
    comps = system.components
    for name, rate in system.rates.items():
        if n_steps % rate:
            raise ParameterError(
                f"{name}: rate {rate} does not divide the {n_steps} macro steps of the run; "
                f"choose a stop time that is a multiple of {rate} steps"
            )
    for lim in system.step_limits:
        if step > lim.h_max:
            warnings.warn(
                f"step h = {step:g} s is above the stability limit {lim.h_max:g} s: {lim.reason}",
                StepSizeWarning,
                stacklevel=3,
            )

    t0 = float(start_time)
    h = float(step)
    clock = _Clock()
    # setup, then the stability check each component reports for its parameters
    set_up: list[tuple[str, Component]] = []
    try:
        for name, comp in comps.items():
            try:
                comp.setup(t0)
            except ComponentError:
                raise  # already names the component and carries its log
            except ParameterError:
                raise
            except (ValueError, KeyError) as exc:
                raise ParameterError(f"{name}: {exc}") from exc
            except Exception as exc:
                raise ComponentError(
                    name, f"setup failed: {type(exc).__name__}: {exc}", time=t0, log=getattr(exc, "log", ())
                ) from exc
            set_up.append((name, comp))
        for name, comp in comps.items():
            limit = comp.max_step()
            if h * system.rates[name] > limit:
                raise ParameterError(
                    f"{name}: communication step {h * system.rates[name]:g} s is above this component's stable "
                    f"limit {limit:g} s for its parameters; use step <= {limit / system.rates[name]:g} s"
                )

        plan = compile_plan(system, clock)
        n_rows = n_steps // record_every + 1
        recorder = _Recorder(system, record, n_rows, check_finite)
    except BaseException:
        # release what was set up (FMU instances) before reporting the set-up problem
        for name, comp in set_up:
            try:
                comp.terminate()
            except Exception as exc:  # pragma: no cover - best effort on the way out
                warnings.warn(f"{name}: terminate failed: {exc}", RuntimeWarning, stacklevel=2)
        raise
    metadata: dict[str, Any] = {
        "system": system.name,
        "start_time": t0,
        "stop_time": float(stop_time),
        "step": h,
        "n_steps": n_steps,
        "record_every": record_every,
        "scheme": scheme,
        "rates": dict(system.rates),
        "extrapolation": dict(system.extrapolation),
        "parameters": {n: {k: _jsonable(v) for k, v in c.parameters.items()} for n, c in comps.items()},
        "components": {n: type(c).__name__ for n, c in comps.items()},
        "connections": [str(c) for c in system.connections],
        "versions": _versions(),
        "status": "running",
    }

    propagate = plan.propagate
    owners = plan.propagate_owner
    steppers = plan.steppers
    after = plan.after_step
    current = ["(master)"]
    n = 0

    def do_propagate() -> None:
        for i, op in enumerate(propagate):
            try:
                op()
            except Exception:
                current[0] = owners[i]
                raise

    bar = _progress_bar(progress, n_steps)
    wall0 = _time.perf_counter()
    failure: BaseException | None = None
    try:
        try:
            do_propagate()
            for name, comp in comps.items():
                current[0] = name
                comp.initialise()
                current[0] = "(master)"
                do_propagate()
            current[0] = "(master)"
            for ex_name, fn in after.items():
                current[0] = ex_name
                fn(0)
        except Exception as exc:
            raise _wrap(current[0], exc, t0, "initialise") from exc
        bar_every = max(1, n_steps // 200)
        gs = scheme == "gauss-seidel"
        leads = plan.extrapolators if gs else {}
        for n in range(n_steps):
            t = t0 + n * h
            clock.n = n
            if leads:
                for ex in leads.values():
                    ex.lead = 0
            try:
                do_propagate()
                if n % record_every == 0:
                    bad = recorder.record(t)
                    if bad is not None:
                        raise _NonFinite(bad)
                for name, do_step, rate in steppers:
                    if rate == 1:
                        current[0] = name
                        if gs:
                            do_propagate()
                        do_step(t, h)
                    else:
                        if n % rate == 0:
                            current[0] = name
                            if gs:
                                do_propagate()
                            do_step(t, h * rate)
                            if name in after:
                                after[name](n + rate)
                        if name in leads:
                            leads[name].lead = 1
                current[0] = "(master)"
            except _NonFinite as exc:
                comp_name = exc.port.split(".")[0]
                raise ComponentError(
                    comp_name, f"non-finite value (NaN or Inf) on recorded port {exc.port}", time=t
                ) from None
            except Exception as exc:
                raise _wrap(current[0], exc, t, "do_step") from exc
            if bar is not None and ((n + 1) % bar_every == 0 or n + 1 == n_steps):
                bar.update(n + 1 - bar.n)
        n = n_steps
        t = t0 + n_steps * h
        clock.n = n_steps
        for ex in leads.values():
            ex.lead = 0
        try:
            do_propagate()
        except Exception as exc:
            raise _wrap(current[0], exc, t, "evaluate") from exc
        if n_steps % record_every == 0:
            bad = recorder.record(t)
            if bad is not None:
                raise ComponentError(bad.split(".")[0], f"non-finite value (NaN or Inf) on recorded port {bad}", time=t)
        metadata["status"] = "completed"
    except KeyboardInterrupt:
        metadata["status"] = "interrupted"
        metadata["interrupted_at"] = t0 + n * h
        warnings.warn(
            f"run interrupted at t = {t0 + n * h:g} s; returning the {recorder.rows} points recorded so far",
            RuntimeWarning,
            stacklevel=2,
        )
    except ComponentError as exc:
        failure = exc
        metadata["status"] = "failed"
        metadata["error"] = str(exc)
    finally:
        if bar is not None:
            bar.close()
        metadata["wall_time"] = _time.perf_counter() - wall0
        for name, comp in comps.items():
            try:
                comp.terminate()
            except Exception as exc:  # pragma: no cover - best effort on the way out
                warnings.warn(f"{name}: terminate failed: {exc}", RuntimeWarning, stacklevel=2)
    result = recorder.result(metadata)
    if output is not None:
        result.save(output)
    if failure is not None:
        failure.result = result  # type: ignore[attr-defined]
        raise failure
    return result


class _NonFinite(Exception):
    def __init__(self, port: str):
        self.port = port


def _wrap(component: str, exc: BaseException, t: float, phase: str) -> ComponentError:
    if isinstance(exc, ComponentError):
        if exc.time is None:
            exc.time = t
        return exc
    log = getattr(exc, "log", ())
    return ComponentError(component, f"{phase} failed: {type(exc).__name__}: {exc}", time=t, log=log)
