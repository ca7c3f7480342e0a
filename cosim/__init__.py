"""pilecosim's co-simulation framework.

The component core (:mod:`cosim.ports`, :mod:`cosim.component`) imports only numpy and
attrs, so that exported FMUs can carry it into hosts that have no networkx or fmpy; the
rest of the public API is loaded on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

from .component import Component, component
from .errors import ComponentError, CosimError, ParameterError, StopRequested, WiringError
from .ports import (
    Causality,
    Port,
    Variability,
    VarType,
    input_port,
    local_port,
    output_port,
    parameter,
)

__all__ = [
    "System",
    "Component",
    "component",
    "FMUComponent",
    "export_fmu",
    "Result",
    "WiringError",
    "ComponentError",
    "ParameterError",
    "CosimError",
    "StopRequested",
    "Observer",
    "Scenario",
    "Quantity",
    "Port",
    "Causality",
    "Variability",
    "VarType",
    "parameter",
    "input_port",
    "output_port",
    "local_port",
    "run_isolated",
    "load_ssp",
    "export_ssp",
    "run_ssp",
]

_LAZY = {
    "System": ("cosim.system", "System"),
    "Result": ("cosim.result", "Result"),
    "FMUComponent": ("cosim.fmu", "FMUComponent"),
    "export_fmu": ("cosim.export", "export_fmu"),
    "run_isolated": ("cosim.testing", "run_isolated"),
    "Observer": ("cosim.observers", "Observer"),
    "Scenario": ("cosim.scenario", "Scenario"),
    "Quantity": ("cosim.scenario", "Quantity"),
    "load_ssp": ("cosim.fmi.ssp", "load_ssp"),
    "export_ssp": ("cosim.fmi.ssp", "export_ssp"),
    "run_ssp": ("cosim.fmi.ssp", "run_ssp"),
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'cosim' has no attribute {name!r}")
