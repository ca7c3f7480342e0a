"""FMI 3.0 co-simulation binding: fmpy's FMU3Slave and the raw ``fmi3*`` functions.

The counterpart of :mod:`cosim.fmi.fmi2` (same methods); FMI 3 value functions take the
number of values besides the number of value references, and fmi3DoStep reports a
termination request through ``terminateSimulation``.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable
from typing import Any

from .model import ModelDescription, raw_function

__all__ = ["Fmi3Binding", "TYPES"]

#: FMI 3 type name -> (port type name, function suffix, ctypes element type)
TYPES: dict[str, tuple[str, str, Any]] = {
    "Float64": ("Real", "Float64", ctypes.c_double),
    "Float32": ("Real", "Float32", ctypes.c_float),
    "Int8": ("Integer", "Int8", ctypes.c_int8),
    "UInt8": ("Integer", "UInt8", ctypes.c_uint8),
    "Int16": ("Integer", "Int16", ctypes.c_int16),
    "UInt16": ("Integer", "UInt16", ctypes.c_uint16),
    "Int32": ("Integer", "Int32", ctypes.c_int32),
    "UInt32": ("Integer", "UInt32", ctypes.c_uint32),
    "Int64": ("Integer", "Int64", ctypes.c_int64),
    "UInt64": ("Integer", "UInt64", ctypes.c_uint64),
    "Enumeration": ("Integer", "Int64", ctypes.c_int64),
    "Boolean": ("Boolean", "Boolean", ctypes.c_bool),
    "String": ("String", "String", ctypes.c_char_p),
}


class Fmi3Binding:
    """One FMI 3 instance (see :class:`cosim.fmi.fmi2.Fmi2Binding` for the method contract)."""

    major = 3

    def __init__(self, md: ModelDescription, unzip_dir: str, instance_name: str):
        from fmpy.fmi3 import FMU3Slave

        self.slave = FMU3Slave(guid=md.token, unzipDirectory=unzip_dir, modelIdentifier=md.model_identifier,
                               instanceName=instance_name)
        self.handle: Any = None

    def instantiate(self, on_log: Callable[[int, str, str], None], owner: Any) -> None:
        def log_message(env: Any, status: int, category: bytes | None, message: bytes | None) -> None:
            on_log(status, category.decode("utf-8", "replace") if category else "",
                   message.decode("utf-8", "replace") if message else "")

        self.slave.instantiate(visible=False, loggingOn=True, logMessage=log_message)
        self.handle = self.slave.component

    def setup_experiment(self, start_time: float) -> None:
        """FMI 3 has no setupExperiment: the start time goes to enterInitializationMode."""

    def enter_initialization(self, start_time: float) -> None:
        self.slave.enterInitializationMode(startTime=float(start_time))

    def exit_initialization(self) -> None:
        self.slave.exitInitializationMode()

    def raw(self, suffix: str) -> Any:
        return raw_function(self.slave, f"fmi3{suffix}")

    @staticmethod
    def value_args(handle: Any, vr_arr: Any, nvr: int, buf: Any, n_values: int) -> tuple:
        return (handle, vr_arr, nvr, buf, n_values)

    def step_function(self) -> Callable[[float, float], tuple[int, bool, float | None]]:
        """``step(t, h) -> (status, terminate_requested, last_successful_time)``."""
        do_step = self.raw("DoStep")
        handle = self.handle
        event = ctypes.c_bool()
        terminate = ctypes.c_bool()
        early = ctypes.c_bool()
        last = ctypes.c_double()
        refs = (ctypes.byref(event), ctypes.byref(terminate), ctypes.byref(early), ctypes.byref(last))

        def step(t: float, h: float) -> tuple[int, bool, float | None]:
            terminate.value = False
            status = do_step(handle, t, h, True, *refs)
            if terminate.value and status in (0, 1, 2):
                # valid up to lastSuccessfulTime after a Discard or an early return, else t + h
                return 0, True, (last.value if status == 2 or early.value else t + h)
            return status, False, None

        return step

    def terminate(self) -> None:
        self.slave.terminate()

    def get_state(self, into: Any = None) -> Any:
        """A new FMU state, or ``into`` (an earlier one) overwritten in place."""
        if into is None:
            return self.slave.getFMUState()
        status = raw_function(self.slave, "fmi3GetFMUState")(self.handle, ctypes.byref(into))
        if status > 1:
            from fmpy.fmi1 import FMICallException

            raise FMICallException(function="fmi3GetFMUState", status=status)
        return into

    def set_state(self, handle: Any) -> None:
        self.slave.setFMUState(handle)

    def free_state(self, handle: Any) -> None:
        self.slave.freeFMUState(handle)

    def free(self) -> None:
        try:
            self.slave.freeInstance()
        finally:
            self.handle = None
