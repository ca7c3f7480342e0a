"""FMI 2.0 / 3.0 co-simulation FMUs as components (the only FMI importer of the project).

``FMUComponent(path, parameters)`` reads the modelDescription with fmpy, exposes its
variables as plain :class:`~cosim.ports.Port` records and drives the FMU through
fmpy's ``FMU2Slave`` / ``FMU3Slave``.  Nothing outside this module (and
:mod:`cosim.export`) sees FMI names, value references or ctypes.

Mapping
-------
* causality ``parameter``/``structuralParameter`` -> parameter, ``input``/``output`` ->
  input/output, ``local``/``calculatedParameter`` -> local (recordable); ``independent``
  (time) is not a port.
* FMI 2 ``Real`` / FMI 3 ``Float64``/``Float32`` -> Real, integer and enumeration types ->
  Integer, ``Boolean``, ``String``.  Unit: the variable's ``unit`` attribute, for FMI 2
  falling back to that of its ``declaredType``.
* Output feedthrough from ModelStructure: no ``dependencies`` attribute -> ``depends_on=None``
  (all inputs, FMI's rule); an empty one -> ``()`` (a state output); otherwise the input
  ports listed.
* FMI 2 scalars ``name[0] .. name[n-1]`` (or ``name[i,j]``) of one causality are regrouped
  into one array port ``name`` when ``group_arrays`` (how :mod:`cosim.export` flattens array
  ports), FMI 3 array variables (``Dimension``) are array ports.

Value access is batched: :meth:`FMUComponent.make_getter` / :meth:`make_setter` precompute
one value-reference array and one value buffer per FMI type and call the shared library
functions (``fmi2GetReal`` ...) directly, once per type per call, without fmpy's per-call
wrapper (which allocates both arrays on every call).

Errors and logging
------------------
The FMU's log messages are captured through the logger callback (kept, last 500, on the
component; forwarded to the ``cosim.fmu`` Python logger at or above ``log_level``).  An FMI
status Warning is a Python ``logging`` warning; Discard, Error and Fatal raise
:class:`~cosim.errors.ComponentError` naming the component, the FMU file and the FMI
function that failed, with the FMU's own log lines in ``log``.
"""

from __future__ import annotations

import ctypes
import difflib
import itertools
import logging
import math
import re
import shutil
import weakref
from collections import deque
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import attrs
import numpy as np

from .component import Component
from .errors import ComponentError, ParameterError
from .ports import Causality, Port, Variability, VarType

__all__ = ["FMUComponent", "FMUState"]

logger = logging.getLogger(__name__)

_STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
_STATUS_LEVEL = [logging.DEBUG, logging.WARNING, logging.WARNING, logging.ERROR, logging.CRITICAL, logging.INFO]

_CAUSALITY = {
    "parameter": Causality.PARAMETER,
    "structuralParameter": Causality.PARAMETER,
    "input": Causality.INPUT,
    "output": Causality.OUTPUT,
    "local": Causality.LOCAL,
    "calculatedParameter": Causality.LOCAL,
}

# FMI type name -> (our type, FMI-3 function suffix, ctypes element type)
_FMI3_TYPES: dict[str, tuple[VarType, str, Any]] = {
    "Float64": (VarType.REAL, "Float64", ctypes.c_double),
    "Float32": (VarType.REAL, "Float32", ctypes.c_float),
    "Int8": (VarType.INTEGER, "Int8", ctypes.c_int8),
    "UInt8": (VarType.INTEGER, "UInt8", ctypes.c_uint8),
    "Int16": (VarType.INTEGER, "Int16", ctypes.c_int16),
    "UInt16": (VarType.INTEGER, "UInt16", ctypes.c_uint16),
    "Int32": (VarType.INTEGER, "Int32", ctypes.c_int32),
    "UInt32": (VarType.INTEGER, "UInt32", ctypes.c_uint32),
    "Int64": (VarType.INTEGER, "Int64", ctypes.c_int64),
    "UInt64": (VarType.INTEGER, "UInt64", ctypes.c_uint64),
    "Enumeration": (VarType.INTEGER, "Int64", ctypes.c_int64),
    "Boolean": (VarType.BOOLEAN, "Boolean", ctypes.c_bool),
    "String": (VarType.STRING, "String", ctypes.c_char_p),
}
_FMI2_TYPES: dict[str, tuple[VarType, str, Any]] = {
    "Real": (VarType.REAL, "Real", ctypes.c_double),
    "Integer": (VarType.INTEGER, "Integer", ctypes.c_int),
    "Enumeration": (VarType.INTEGER, "Integer", ctypes.c_int),
    "Boolean": (VarType.BOOLEAN, "Boolean", ctypes.c_int),
    "String": (VarType.STRING, "String", ctypes.c_char_p),
}

_ELEMENT_RE = re.compile(r"^(?P<base>.+)\[(?P<idx>\d+(?:,\d+)*)\]$")


# --------------------------------------------------------------------------- FMI 2 logging
# fmpy's logger proxy (which formats the printf-style FMI 2 message in C) keeps ONE global
# Python callback, so every FMI 2 instance shares this function; the instance is found from
# the componentEnvironment pointer we hand to fmi2Instantiate.
_FMI2_TARGETS: dict[int, "weakref.ref[FMUComponent]"] = {}
_env_counter = itertools.count(1)


def _fmi2_log(env: Any, instance_name: bytes | None, status: int, category: bytes | None, message: bytes | None) -> None:
    target = _FMI2_TARGETS.get(env or 0)
    comp = target() if target is not None else None
    text = message.decode("utf-8", "replace") if message else ""
    if comp is None:
        # not ours (e.g. fmpy.simulate_fmu with its default callbacks): behave like fmpy
        label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
        print(f"[{label.upper()}] {text}")
        return
    comp._on_log(status, category.decode("utf-8", "replace") if category else "", text)


_fmi2_callbacks_cache: dict[str, Any] = {}


def _fmi2_logger_fn() -> Any:
    from fmpy.fmi2 import fmi2CallbackLoggerTYPE

    if "logger" not in _fmi2_callbacks_cache:
        _fmi2_callbacks_cache["logger"] = fmi2CallbackLoggerTYPE(_fmi2_log)
    return _fmi2_callbacks_cache["logger"]


# --------------------------------------------------------------------------- records
@attrs.define
class _Var:
    """Where one port lives in the FMU: its FMI type, value references and element count."""

    port: Port
    kind: str  # function suffix: Real/Integer/Boolean/String (FMI 2), Float64/... (FMI 3)
    ctype: Any
    vrs: list[int]
    n_values: int


@attrs.define
class FMUState:
    """An opaque FMU state from getFMUstate; freed when the component terminates."""

    owner: str
    handle: Any


def _parse_start(text: Any, vtype: VarType, shape: tuple[int, ...]) -> Any:
    if text is None:
        if shape:
            return np.zeros(shape)
        return {VarType.REAL: 0.0, VarType.INTEGER: 0, VarType.BOOLEAN: False, VarType.STRING: ""}[vtype]
    if vtype is VarType.STRING:
        return str(text)
    if shape:
        vals = np.array([float(v) for v in str(text).split()], dtype=float)
        return np.array(np.broadcast_to(vals, (math.prod(shape),)).reshape(shape)) if vals.size == 1 else vals.reshape(shape)
    if vtype is VarType.REAL:
        return float(text)
    if vtype is VarType.BOOLEAN:
        return str(text).strip().lower() in ("true", "1")
    return int(text)


def _num(text: Any) -> float | None:
    try:
        return None if text is None else float(text)
    except (TypeError, ValueError):
        return None


class FMUComponent(Component):
    """An FMI 2.0 or 3.0 co-simulation FMU behind the component contract.

    ``parameters`` override FMU parameter start values (checked against the
    modelDescription: unknown names, non-parameters, wrong types and values outside
    min/max raise :class:`~cosim.errors.ParameterError`).  They are applied after
    instantiation, before initialisation.  ``group_arrays`` regroups FMI 2 scalars
    ``x[0]..x[n-1]`` into one array port ``x``.  ``log_level`` is the lowest Python logging
    level at which the FMU's messages are forwarded to the ``cosim.fmu`` logger (all are
    kept in :attr:`log`).  The FMU is always instantiated with ``loggingOn``: some FMUs
    (pythonfmu's) drop even their Fatal messages otherwise.
    """

    def __init__(
        self,
        path: str | Path,
        parameters: dict[str, Any] | None = None,
        *,
        group_arrays: bool = True,
        log_level: int = logging.WARNING,
    ):
        from fmpy import read_model_description

        self.path = Path(path)
        if not self.path.exists():
            raise FileNotFoundError(f"FMUComponent: no FMU file {str(self.path)!r}")
        try:
            md = read_model_description(str(self.path), validate=False)
        except Exception as exc:
            raise ParameterError(f"FMUComponent: cannot read the modelDescription of {self.path.name}: {exc}") from exc
        if md.coSimulation is None:
            raise ParameterError(
                f"FMUComponent: {self.path.name} ({md.modelName}) has no CoSimulation interface; "
                "only co-simulation FMUs can be imported"
            )
        self.model_description = md
        self.fmi_major = int(str(md.fmiVersion).split(".")[0])
        if self.fmi_major not in (2, 3):
            raise ParameterError(f"FMUComponent: {self.path.name} is FMI {md.fmiVersion}; only FMI 2.0 and 3.0 are supported")
        self.model_name: str = md.modelName
        self.description = md.description or ""  # type: ignore[misc]
        self.log_level = log_level
        self.log: deque[str] = deque(maxlen=500)
        self._group = group_arrays
        self._vars: dict[str, _Var] = {}
        self._ports: dict[str, Port] = {}
        self._build_ports()
        self._param_values: dict[str, Any] = {
            n: p.start for n, p in self._ports.items() if p.causality is Causality.PARAMETER
        }
        self._overrides: dict[str, Any] = {}
        self._slave: Any = None
        self._unzip_dir: str | None = None
        self._handle: Any = None
        self._fn: dict[str, Any] = {}
        self._states: list[FMUState] = []
        self._env_key = 0
        self._initialised = False
        self._failed = False
        self._step_gen = 0
        self._cache_gen = -1
        self._state_cache: dict[str, Any] = {}
        self._input_cache: dict[str, np.ndarray] = {}
        for name, value in (parameters or {}).items():
            self._set_parameter(name, value)

    # ------------------------------------------------------------------ ports
    def _build_ports(self) -> None:
        md = self.model_description
        table = _FMI2_TYPES if self.fmi_major == 2 else _FMI3_TYPES
        groups: dict[tuple[str, str], list[tuple[tuple[int, ...], Any]]] = {}
        singles: list[Any] = []
        for v in md.modelVariables:
            if v.causality not in _CAUSALITY or v.type not in table:
                continue
            if self.fmi_major == 3 and v.shape and table[v.type][0] is not VarType.REAL:
                # ports may only be Real arrays (cosim.ports): leave this one out, loudly
                logger.warning(
                    "FMU %s: %s array variable %r is not supported and is not exposed as a port",
                    self.path.name, v.type, v.name,
                )
                continue
            m = _ELEMENT_RE.match(v.name) if (self._group and self.fmi_major == 2) else None
            if m and table[v.type][0] is VarType.REAL:
                idx = tuple(int(i) for i in m.group("idx").split(","))
                groups.setdefault((m.group("base"), v.causality), []).append((idx, v))
            else:
                singles.append(v)
        # a group becomes an array port only if its indices fill a whole box 0..n-1
        port_of_var: dict[int, str] = {}
        entries: list[tuple[int, str, list[Any], tuple[int, ...]]] = []  # (order, name, vars, shape)
        for (base, _caus), members in groups.items():
            ndim = {len(i) for i, _ in members}
            shape = tuple(max(i[k] for i, _ in members) + 1 for k in range(next(iter(ndim)))) if len(ndim) == 1 else ()
            if (
                len(ndim) != 1
                or len(members) != math.prod(shape)
                or len({i for i, _ in members}) != len(members)
                or any(m.name == base for m in singles)
            ):
                singles.extend(v for _, v in members)
                continue
            members.sort(key=lambda iv: iv[0])
            first = members[0][1]
            entries.append((md.modelVariables.index(first), base, [v for _, v in members], shape))
        for v in singles:
            entries.append((md.modelVariables.index(v), v.name, [v], tuple(v.shape or ()) if self.fmi_major == 3 else ()))
        entries.sort()

        members_of: dict[str, list[Any]] = {}
        deps_by_var: dict[int, Any] = {}
        for u in md.outputs:
            if u.variable is not None:
                deps_by_var[id(u.variable)] = u.dependencies

        for _, name, members, shape in entries:
            v = members[0]
            vtype, kind, ctype = table[v.type]
            causality = _CAUSALITY[v.causality]
            unit = v.unit or (getattr(v.declaredType, "unit", None) if v.declaredType is not None else None) or ""
            if len(members) > 1:
                start = np.array([_parse_start(m.start, vtype, ()) for m in members], dtype=float).reshape(shape)
            else:
                start = _parse_start(v.start, vtype, shape)
            for m in members:
                port_of_var[id(m)] = name
            members_of[name] = members
            try:
                variability = Variability(v.variability) if v.variability else None
            except ValueError:
                variability = None
            self._ports[name] = Port(
                name=name,
                causality=causality,
                type=vtype,
                variability=variability,
                unit=unit,
                start=start,
                description=v.description or "",
                shape=shape,
                min=_num(v.min),
                max=_num(v.max),
                depends_on=None,
            )
            n_values = math.prod(shape) if shape else 1
            self._vars[name] = _Var(self._ports[name], kind, ctype, [m.valueReference for m in members], n_values)

        # output feedthrough: union over the elements of a (regrouped) port
        for name, var in self._vars.items():
            port = var.port
            if port.causality is not Causality.OUTPUT:
                if port.causality is not Causality.PARAMETER:
                    self._ports[name] = attrs.evolve(port, depends_on=())
                    var.port = self._ports[name]
                continue
            deps: list[str] | None = []
            for m in members_of[name]:
                d = deps_by_var.get(id(m), None)
                if id(m) not in deps_by_var or d is None:
                    deps = None
                    break
                for dv in d:
                    pn = port_of_var.get(id(dv))
                    if pn is not None and self._ports[pn].causality is Causality.INPUT and pn not in deps:
                        deps.append(pn)
            self._ports[name] = attrs.evolve(port, depends_on=None if deps is None else tuple(deps))
            var.port = self._ports[name]

    @property
    def ports(self) -> dict[str, Port]:
        return dict(self._ports)

    @property
    def parameters(self) -> dict[str, Any]:
        return {n: (v.copy() if isinstance(v, np.ndarray) else v) for n, v in self._param_values.items()}

    def _label(self) -> str:
        return self.instance_name or self.model_name

    def _who(self) -> str:
        return f"{self._label()} (FMU {self.path.name})"

    # ------------------------------------------------------------------ parameters
    def _set_parameter(self, name: str, value: Any) -> None:
        port = self._ports.get(name)
        if port is None or port.causality is not Causality.PARAMETER:
            params = [n for n, p in self._ports.items() if p.causality is Causality.PARAMETER]
            close = difflib.get_close_matches(name, params, n=3, cutoff=0.5)
            what = f" ({name!r} is an {port.causality.value}, not a parameter)" if port is not None else ""
            hint = (
                f"; did you mean {' or '.join(repr(c) for c in close)}?"
                if close
                else (f"; its parameters are {', '.join(params)}" if params else "; it has no parameters")
            )
            raise ParameterError(f"{self._who()}: no parameter {name!r}{what}{hint}")
        value = self._check_value(port, value)
        self._param_values[name] = value
        self._overrides[name] = value
        self._ports[name] = attrs.evolve(port, start=value)
        self._vars[name].port = self._ports[name]

    def _check_value(self, port: Port, value: Any) -> Any:
        unit = f" {port.unit}" if port.unit else ""
        try:
            if port.type is VarType.REAL:
                arr = np.asarray(value, dtype=float)
                if arr.shape != port.shape:
                    raise ValueError(f"shape {arr.shape}, expected {port.shape or 'a scalar'}")
                converted: Any = arr.copy() if port.shape else float(arr)
            elif port.type is VarType.INTEGER:
                if isinstance(value, bool) or int(value) != value:
                    raise ValueError("not a whole number")
                converted, arr = int(value), np.asarray(int(value), dtype=float)
            elif port.type is VarType.BOOLEAN:
                if not isinstance(value, (bool, np.bool_, int)) or value not in (0, 1):
                    raise ValueError("not a boolean")
                converted, arr = bool(value), None
            else:
                converted, arr = str(value), None
        except (TypeError, ValueError) as exc:
            raise ParameterError(
                f"{self._who()}: parameter {port.name!r} = {value!r}{unit} is invalid ({exc}); "
                f"expected a {port.type.value}" + (f" array of shape {port.shape}" if port.shape else "")
            ) from None
        if arr is not None and port.type is VarType.REAL and not np.all(np.isfinite(arr)):
            raise ParameterError(f"{self._who()}: parameter {port.name!r} = {value!r}{unit} is invalid; expected a finite value")
        if arr is not None and (
            (port.min is not None and np.any(arr < port.min)) or (port.max is not None and np.any(arr > port.max))
        ):
            lo = "-inf" if port.min is None else f"{port.min:g}"
            hi = "inf" if port.max is None else f"{port.max:g}"
            raise ParameterError(
                f"{self._who()}: parameter {port.name!r} = {value!r}{unit} is out of range; expected a value in [{lo}, {hi}]"
            )
        return converted

    # ------------------------------------------------------------------ FMI plumbing
    def _on_log(self, status: int, category: str, message: str) -> None:
        label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
        line = f"[{label}] {category + ': ' if category else ''}{message}"
        self.log.append(line)
        level = _STATUS_LEVEL[status] if 0 <= status < len(_STATUS_LEVEL) else logging.ERROR
        if level >= self.log_level:
            logger.log(level, "%s: %s", self._who(), line)

    def _fail(self, function: str, status: int | None, detail: str = "") -> ComponentError:
        label = _STATUS[status] if status is not None and 0 <= status < len(_STATUS) else "exception"
        if status is not None and status >= 3:
            # after Error/Fatal only fmi*FreeInstance is allowed (FMI 2, 4.2.4; FMI 3, 3.2)
            self._failed = True
        msg = f"FMU {self.path.name}: {function} failed with status {label}"
        if detail:
            msg += f": {detail}"
        return ComponentError(self._label(), msg, log=list(self.log))

    def _check(self, function: str, status: int) -> None:
        """Status of a raw FMI call: Warning -> logging warning, worse -> ComponentError."""
        if status == 1:
            logger.warning("%s: %s returned Warning%s", self._who(), function, f" ({self.log[-1]})" if self.log else "")
        elif status != 0:
            raise self._fail(function, status)

    def _call(self, function: str, fn: Callable[..., Any], *args: Any) -> Any:
        """Call an fmpy method, turning FMICallException into ComponentError."""
        from fmpy.fmi1 import FMICallException

        try:
            return fn(*args)
        except FMICallException as exc:
            raise self._fail(function, exc.status) from None
        except ComponentError:
            raise
        except Exception as exc:
            raise self._fail(function, None, f"{type(exc).__name__}: {exc}") from exc

    def _raw(self, suffix: str) -> Any:
        name = f"fmi{self.fmi_major}{suffix}"
        fn = self._fn.get(name)
        if fn is None:
            fn = self._slave._functions[name]
            self._fn[name] = fn
        return fn

    def _require_instance(self, what: str) -> None:
        if self._slave is None:
            raise ComponentError(self._label(), f"FMU {self.path.name}: {what} needs setup() first (the FMU is not instantiated)")

    # ------------------------------------------------------------------ contract
    def setup(self, start_time: float = 0.0) -> None:
        from fmpy import extract

        if self._slave is not None:
            self._free()
        md = self.model_description
        self._unzip_dir = extract(str(self.path))
        weakref.finalize(self, shutil.rmtree, self._unzip_dir, True)
        name = self.instance_name or md.modelName
        ident = md.coSimulation.modelIdentifier
        token = md.guid if self.fmi_major == 2 else md.instantiationToken
        if self.fmi_major == 2:
            from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions
            from fmpy import calloc, free

            slave = FMU2Slave(guid=token, unzipDirectory=self._unzip_dir, modelIdentifier=ident, instanceName=name)
            self._env_key = next(_env_counter)
            _FMI2_TARGETS[self._env_key] = weakref.ref(self)
            cb = fmi2CallbackFunctions()
            cb.logger = _fmi2_logger_fn()
            cb.allocateMemory = type(cb.allocateMemory)(calloc)
            cb.freeMemory = type(cb.freeMemory)(free)
            cb.componentEnvironment = self._env_key
            try:
                from fmpy.logging import addLoggerProxy

                addLoggerProxy(ctypes.byref(cb))
            except Exception:  # pragma: no cover - proxy library missing: messages unformatted
                pass
            self._callbacks = cb
            self._slave = slave
            # loggingOn must be true: some FMUs (pythonfmu's) drop even their Fatal messages
            # otherwise (and send them without a category, so categories cannot be narrowed);
            # _on_log filters by level instead
            self._call("fmi2Instantiate", lambda: slave.instantiate(visible=False, callbacks=cb, loggingOn=True))
            self._handle = slave.component
            self._call("fmi2SetupExperiment", lambda: slave.setupExperiment(startTime=float(start_time)))
            self._apply_overrides()
            self._call("fmi2EnterInitializationMode", slave.enterInitializationMode)
        else:
            from fmpy.fmi3 import FMU3Slave

            slave = FMU3Slave(guid=token, unzipDirectory=self._unzip_dir, modelIdentifier=ident, instanceName=name)
            self._slave = slave

            def on_log(env: Any, status: int, category: bytes | None, message: bytes | None) -> None:
                self._on_log(status, category.decode("utf-8", "replace") if category else "",
                             message.decode("utf-8", "replace") if message else "")

            self._call("fmi3InstantiateCoSimulation",
                       lambda: slave.instantiate(visible=False, loggingOn=True, logMessage=on_log))
            self._handle = slave.component
            self._apply_overrides()
            self._call("fmi3EnterInitializationMode", lambda: slave.enterInitializationMode(startTime=float(start_time)))
        self._initialised = False
        self._failed = False

    def _apply_overrides(self) -> None:
        if self._overrides:
            names = list(self._overrides)
            self.make_setter(names)([self._overrides[n] for n in names])

    def initialise(self) -> None:
        self._require_instance("initialise")
        self._call(f"fmi{self.fmi_major}ExitInitializationMode", self._slave.exitInitializationMode)
        self._step_gen += 1
        self._initialised = True

    def do_step(self, t: float, h: float) -> None:
        self._step_gen += 1
        if self.fmi_major == 2:
            status = self._raw("DoStep")(self._handle, t, h, 1)
            if status:
                self._check("fmi2DoStep", status)
            return
        event = ctypes.c_bool()
        terminate = ctypes.c_bool()
        early = ctypes.c_bool()
        last = ctypes.c_double()
        status = self._raw("DoStep")(
            self._handle, t, h, True, ctypes.byref(event), ctypes.byref(terminate), ctypes.byref(early), ctypes.byref(last)
        )
        if status:
            self._check("fmi3DoStep", status)
        if terminate.value:
            raise ComponentError(
                self._label(), f"FMU {self.path.name}: fmi3DoStep requested termination at t = {last.value:g} s",
                log=list(self.log),
            )

    def terminate(self) -> None:
        if self._slave is None:
            return
        try:
            if not self._failed:
                self._call(f"fmi{self.fmi_major}Terminate", self._slave.terminate)
        finally:
            self._free()

    def _free(self) -> None:
        slave, self._slave = self._slave, None
        if slave is None:
            return
        try:
            for st in self._states:
                try:
                    (slave.freeFMUstate if self.fmi_major == 2 else slave.freeFMUState)(st.handle)
                except Exception:
                    pass
            self._states.clear()
            slave.freeInstance()
        finally:
            self._fn.clear()
            self._handle = None
            _FMI2_TARGETS.pop(self._env_key, None)
            if self._unzip_dir is not None:
                shutil.rmtree(self._unzip_dir, ignore_errors=True)
                self._unzip_dir = None

    def get_state(self) -> FMUState:
        self._require_instance("get_state")
        if not self.model_description.coSimulation.canGetAndSetFMUstate:
            raise NotImplementedError(
                f"{self._who()}: the FMU does not support getFMUstate/setFMUstate (canGetAndSetFMUstate is false)"
            )
        fn = self._slave.getFMUstate if self.fmi_major == 2 else self._slave.getFMUState
        handle = self._call(f"fmi{self.fmi_major}GetFMUstate", fn)
        state = FMUState(self._label(), handle)
        self._states.append(state)
        return state

    def set_state(self, state: Any) -> None:
        self._require_instance("set_state")
        if not self.model_description.coSimulation.canGetAndSetFMUstate:
            raise NotImplementedError(
                f"{self._who()}: the FMU does not support getFMUstate/setFMUstate (canGetAndSetFMUstate is false)"
            )
        if not isinstance(state, FMUState) or state not in self._states:
            raise ValueError(f"{self._who()}: set_state needs a state returned by this instance's get_state()")
        fn = self._slave.setFMUstate if self.fmi_major == 2 else self._slave.setFMUState
        self._step_gen += 1
        self._call(f"fmi{self.fmi_major}SetFMUstate", fn, state.handle)

    # ------------------------------------------------------------------ value access
    def set(self, name: str, value: Any) -> None:
        port = self._port(name)
        if port.causality is Causality.OUTPUT:
            raise KeyError(f"{self._who()}: {name!r} is an output and cannot be set")
        if port.causality is Causality.PARAMETER:
            # validated and remembered, so that a later setup (re)applies it and
            # ``parameters`` reports it; sent to the FMU too if it is instantiated
            self._set_parameter(name, value)
            if self._slave is None:
                return
            value = self._param_values[name]
        elif self._slave is None:
            raise KeyError(f"{self._who()}: {name!r} can only be set after setup (the FMU is not instantiated)")
        self.make_setter([name])([value])

    def get(self, name: str) -> Any:
        port = self._port(name)
        if self._slave is None:
            if port.causality is Causality.PARAMETER:
                v = self._param_values[name]
            else:
                v = port.start
            return v.copy() if isinstance(v, np.ndarray) else v
        return self.make_getter([name])()[0]

    def _plan(self, names: Sequence[str]) -> list[tuple[str, Any, list[int], list[tuple[int, int, int, tuple[int, ...], VarType]]]]:
        """Group ports by FMI type: (kind, ctype, value refs, [(position, offset, count, shape, type)])."""
        plan: dict[str, tuple[str, Any, list[int], list[tuple[int, int, int, tuple[int, ...], VarType]]]] = {}
        offsets: dict[str, int] = {}
        for pos, name in enumerate(names):
            if name not in self._vars:
                self._port(name)  # raises the KeyError with suggestions
            var = self._vars[name]
            kind, ctype, vrs, slots = plan.setdefault(var.kind, (var.kind, var.ctype, [], []))
            off = offsets.get(var.kind, 0)
            vrs.extend(var.vrs)
            slots.append((pos, off, var.n_values, var.port.shape, var.port.type))
            offsets[var.kind] = off + var.n_values
        return list(plan.values())

    def make_getter(self, names: Sequence[str]) -> Callable[[], list[Any]]:
        """Batched getter; state outputs are served from a per-step cache once initialised.

        An output whose ModelStructure dependencies are empty depends on no input, so in
        step mode its value can only change in doStep, setFMUstate or when a parameter is
        set; every getter of such outputs shares one cache keyed by a counter those calls
        advance.  The master reads state outputs twice per step (propagation, recording)
        and this saves the second FMI call.
        """
        raw = self._make_raw_getter(names)
        names = list(names)
        ports = self._ports
        if not names or not all(
            ports[n].causality is Causality.OUTPUT and ports[n].depends_on == () for n in names
        ):
            return raw
        arrays = [n for n in names if ports[n].shape]

        def get_state_outputs() -> list[Any]:
            if self._initialised and self._cache_gen == self._step_gen:
                cache = self._state_cache
                try:
                    vals = [cache[n] for n in names]
                except KeyError:
                    pass
                else:
                    if arrays:
                        vals = [v.copy() if isinstance(v, np.ndarray) else v for v in vals]
                    return vals
            vals = raw()
            if self._initialised:
                if self._cache_gen != self._step_gen:
                    self._state_cache = {}
                    self._cache_gen = self._step_gen
                self._state_cache.update(zip(names, [v.copy() if isinstance(v, np.ndarray) else v for v in vals]
                                             if arrays else vals))
            return vals

        return get_state_outputs

    def _make_raw_getter(self, names: Sequence[str]) -> Callable[[], list[Any]]:
        self._require_instance("make_getter")
        names = list(names)
        plan = self._plan(names)
        v3 = self.fmi_major == 3
        handle = self._handle
        fetchers: list[Callable[[list[Any]], None]] = []
        for kind, ctype, vrs, slots in plan:
            n_vals = sum(s[2] for s in slots)
            vr_arr = (ctypes.c_uint * len(vrs))(*vrs)
            buf = (ctype * n_vals)()
            fn = self._raw(f"Get{kind}")
            fname = f"fmi{self.fmi_major}Get{kind}"
            nvr = len(vrs)
            args = (handle, vr_arr, nvr, buf, n_vals) if v3 else (handle, vr_arr, nvr, buf)
            scalar_real = all(not s[3] for s in slots) and kind in ("Real", "Float64")
            if len(plan) == 1 and scalar_real and [s[0] for s in slots] == list(range(len(names))):
                # the common case: only Real scalars, in order; one C call, one slice copy
                check = self._check

                def get_reals(fn: Any = fn, args: tuple = args, buf: Any = buf, fname: str = fname) -> list[Any]:
                    status = fn(*args)
                    if status:
                        check(fname, status)
                    return buf[:]

                return get_reals

            def fetch(out: list[Any], fn: Any = fn, args: tuple = args, buf: Any = buf, fname: str = fname,
                      slots: list = slots, kind: str = kind) -> None:
                status = fn(*args)
                if status:
                    self._check(fname, status)
                for pos, off, count, shape, vtype in slots:
                    if shape:
                        out[pos] = np.array(buf[off:off + count], dtype=float).reshape(shape)
                    elif vtype is VarType.BOOLEAN:
                        out[pos] = bool(buf[off])
                    elif vtype is VarType.STRING:
                        raw = buf[off]
                        out[pos] = raw.decode("utf-8") if raw is not None else ""
                    else:
                        out[pos] = buf[off]

            fetchers.append(fetch)
        n = len(names)

        def get_all() -> list[Any]:
            out: list[Any] = [None] * n
            for f in fetchers:
                f(out)
            return out

        return get_all

    def make_setter(self, names: Sequence[str]) -> Callable[[Sequence[Any]], None]:
        """Batched setter: one fmi*Set<Type> call per FMI type."""
        put = self._make_raw_setter(names)
        if any(self._port(n).causality is not Causality.INPUT for n in names):
            # a parameter may change any output, also a state one: drop the state cache
            def put_and_invalidate(values: Sequence[Any]) -> None:
                self._step_gen += 1
                put(values)

            return put_and_invalidate
        return put

    def _make_raw_setter(self, names: Sequence[str]) -> Callable[[Sequence[Any]], None]:
        self._require_instance("make_setter")
        names = list(names)
        for name in names:
            if self._port(name).causality is Causality.OUTPUT:
                raise KeyError(f"{self._who()}: {name!r} is an output and cannot be set")
        plan = self._plan(names)
        v3 = self.fmi_major == 3
        handle = self._handle
        putters: list[Callable[[Sequence[Any]], None]] = []
        for kind, ctype, vrs, slots in plan:
            n_vals = sum(s[2] for s in slots)
            vr_arr = (ctypes.c_uint * len(vrs))(*vrs)
            buf = (ctype * n_vals)()
            fn = self._raw(f"Set{kind}")
            fname = f"fmi{self.fmi_major}Set{kind}"
            nvr = len(vrs)
            args = (handle, vr_arr, nvr, buf, n_vals) if v3 else (handle, vr_arr, nvr, buf)
            scalar_real = all(not s[3] for s in slots) and kind in ("Real", "Float64")
            if len(plan) == 1 and scalar_real and [s[0] for s in slots] == list(range(len(names))):
                check = self._check

                def set_reals(values: Sequence[Any], fn: Any = fn, args: tuple = args, buf: Any = buf,
                              fname: str = fname, n: int = n_vals) -> None:
                    try:
                        buf[:] = values
                    except TypeError:
                        buf[:] = [float(v) for v in values]
                    status = fn(*args)
                    if status:
                        check(fname, status)

                return set_reals

            def put(values: Sequence[Any], fn: Any = fn, args: tuple = args, buf: Any = buf, fname: str = fname,
                    slots: list = slots, kind: str = kind) -> None:
                for pos, off, count, shape, vtype in slots:
                    v = values[pos]
                    if shape:
                        arr = np.asarray(v, dtype=float)
                        if arr.shape != shape:
                            raise ValueError(f"{self._who()}.{names[pos]}: expected shape {shape}, got {arr.shape}")
                        buf[off:off + count] = arr.reshape(-1).tolist()
                        if names[pos] in self._input_cache:
                            self._input_cache[names[pos]][...] = arr
                    elif vtype is VarType.STRING:
                        buf[off] = str(v).encode("utf-8")
                    elif vtype is VarType.BOOLEAN:
                        buf[off] = bool(v)
                    elif vtype is VarType.INTEGER:
                        buf[off] = int(v)
                    else:
                        buf[off] = float(v)
                status = fn(*args)
                if status:
                    self._check(fname, status)

            putters.append(put)
        if len(putters) == 1:
            return putters[0]

        def set_all(values: Sequence[Any]) -> None:
            for p in putters:
                p(values)

        return set_all

    def make_element_setter(self, name: str, index: int) -> Callable[[Any], None]:
        """Set one element of an array input (used by the master for ``comp.port[i]`` targets)."""
        self._require_instance("make_element_setter")
        var = self._vars[name]
        if self.fmi_major == 2:
            # FMI 2 arrays are flattened scalars: the element has its own value reference
            if not 0 <= index < len(var.vrs):
                raise IndexError(f"{self._who()}.{name}: index {index} out of range 0..{len(var.vrs) - 1}")
            fn = self._raw(f"Set{var.kind}")
            vr_arr = (ctypes.c_uint * 1)(var.vrs[index])
            buf = (ctypes.c_double * 1)()
            handle = self._handle

            def set_el(v: Any) -> None:
                buf[0] = float(v)
                status = fn(handle, vr_arr, 1, buf)
                if status:
                    self._check(f"fmi2Set{var.kind}", status)

            return set_el
        # FMI 3 sets an array variable as a whole: keep the last values set and patch one
        cache = self._input_cache.setdefault(name, np.array(self.get(name), dtype=float))
        put = self.make_setter([name])
        flat = cache.reshape(-1)

        def set_el3(v: Any) -> None:
            flat[index] = float(v)
            put([cache])

        return set_el3
