"""FMI 2.0 co-simulation binding: fmpy's FMU2Slave and the raw ``fmi2*`` functions.

One of the two modules (with :mod:`cosim.fmi.fmi3`) that know FMI function names and
ctypes; :class:`cosim.fmi.component.FMUComponent` drives either through the same methods.
"""

from __future__ import annotations

import ctypes
import itertools
import weakref
from collections.abc import Callable
from typing import Any

from .model import ModelDescription, raw_function

__all__ = ["Fmi2Binding", "TYPES"]

#: FMI 2 type name -> (port type name, function suffix, ctypes element type)
TYPES: dict[str, tuple[str, str, Any]] = {
    "Real": ("Real", "Real", ctypes.c_double),
    "Integer": ("Integer", "Integer", ctypes.c_int),
    "Enumeration": ("Integer", "Integer", ctypes.c_int),
    "Boolean": ("Boolean", "Boolean", ctypes.c_int),
    "String": ("String", "String", ctypes.c_char_p),
}

_STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
_DISCARD = 2
_LAST_SUCCESSFUL_TIME = 2  # fmi2StatusKind
_TERMINATED = 3

# fmpy's logger proxy (which formats the printf-style FMI 2 message in C) keeps ONE global
# Python callback, so every FMI 2 instance shares this function; the instance is found from
# the componentEnvironment pointer handed to fmi2Instantiate.
_TARGETS: dict[int, Callable[[int, str, str], None]] = {}
_env_counter = itertools.count(1)
_callback_cache: dict[str, Any] = {}


def _log(env: Any, instance_name: bytes | None, status: int, category: bytes | None, message: bytes | None) -> None:
    target = _TARGETS.get(env or 0)
    text = message.decode("utf-8", "replace") if message else ""
    if target is None:
        # not ours (e.g. fmpy.simulate_fmu with its default callbacks): behave like fmpy
        label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
        print(f"[{label.upper()}] {text}")
        return
    target(status, category.decode("utf-8", "replace") if category else "", text)


def _logger_fn() -> Any:
    from fmpy.fmi2 import fmi2CallbackLoggerTYPE

    if "logger" not in _callback_cache:
        _callback_cache["logger"] = fmi2CallbackLoggerTYPE(_log)
    return _callback_cache["logger"]


class Fmi2Binding:
    """One FMI 2 instance; ``call`` wraps fmpy calls into the owner's error handling."""

    major = 2

    def __init__(self, md: ModelDescription, unzip_dir: str, instance_name: str):
        from fmpy.fmi2 import FMU2Slave

        self.slave = FMU2Slave(guid=md.token, unzipDirectory=unzip_dir, modelIdentifier=md.model_identifier,
                               instanceName=instance_name)
        self.handle: Any = None
        self._env_key = 0
        self._callbacks: Any = None

    def instantiate(self, on_log: Callable[[int, str, str], None], owner: Any) -> None:
        from fmpy import calloc, free
        from fmpy.fmi2 import fmi2CallbackFunctions

        self._env_key = next(_env_counter)
        ref = weakref.ref(owner)

        def forward(status: int, category: str, message: str) -> None:
            if ref() is not None:
                on_log(status, category, message)

        _TARGETS[self._env_key] = forward
        cb = fmi2CallbackFunctions()
        cb.logger = _logger_fn()
        cb.allocateMemory = type(cb.allocateMemory)(calloc)
        cb.freeMemory = type(cb.freeMemory)(free)
        cb.componentEnvironment = self._env_key
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(ctypes.byref(cb))
        except Exception:  # pragma: no cover - proxy library missing: messages unformatted
            pass
        self._callbacks = cb
        # loggingOn must be true: some FMUs (pythonfmu's) drop even their Fatal messages
        # otherwise (and send them without a category); the owner filters by level
        self.slave.instantiate(visible=False, callbacks=cb, loggingOn=True)
        self.handle = self.slave.component

    def setup_experiment(self, start_time: float) -> None:
        self.slave.setupExperiment(startTime=float(start_time))

    def enter_initialization(self, start_time: float) -> None:
        self.slave.enterInitializationMode()

    def exit_initialization(self) -> None:
        self.slave.exitInitializationMode()

    def raw(self, suffix: str) -> Any:
        return raw_function(self.slave, f"fmi2{suffix}")

    @staticmethod
    def value_args(handle: Any, vr_arr: Any, nvr: int, buf: Any, n_values: int) -> tuple:
        return (handle, vr_arr, nvr, buf)

    def step_function(self) -> Callable[[float, float], tuple[int, bool, float | None]]:
        """``step(t, h) -> (status, terminate_requested, last_successful_time)``.

        A Discard may mean the FMU asks to end the run: fmi2GetBooleanStatus(fmi2Terminated)
        tells, and fmi2GetRealStatus(fmi2LastSuccessfulTime) up to when it is valid.
        """
        do_step = self.raw("DoStep")
        get_bool = self.raw("GetBooleanStatus")
        get_real = self.raw("GetRealStatus")
        handle = self.handle

        def step(t: float, h: float) -> tuple[int, bool, float | None]:
            status = do_step(handle, t, h, 1)
            if status != _DISCARD:
                return status, False, None
            flag = ctypes.c_int(0)
            if get_bool(handle, _TERMINATED, ctypes.byref(flag)) != 0 or not flag.value:
                return status, False, None
            last = ctypes.c_double(t)
            if get_real(handle, _LAST_SUCCESSFUL_TIME, ctypes.byref(last)) != 0:
                last.value = t
            return 0, True, last.value

        return step

    def terminate(self) -> None:
        self.slave.terminate()

    def get_state(self, into: Any = None) -> Any:
        """A new FMU state, or ``into`` (an earlier one) overwritten in place."""
        if into is None:
            return self.slave.getFMUstate()
        status = raw_function(self.slave, "fmi2GetFMUstate")(self.handle, ctypes.byref(into))
        if status > 1:
            from fmpy.fmi1 import FMICallException

            raise FMICallException(function="fmi2GetFMUstate", status=status)
        return into

    def set_state(self, handle: Any) -> None:
        self.slave.setFMUstate(handle)

    def free_state(self, handle: Any) -> None:
        self.slave.freeFMUstate(handle)

    def free(self) -> None:
        try:
            self.slave.freeInstance()
        finally:
            _TARGETS.pop(self._env_key, None)
            self.handle = None
