"""A harness for testing one component in isolation: scripted inputs, recorded outputs.

``run_isolated(component, inputs={"F": lambda t: ...}, step=h, stop_time=T)`` wires the
component to a :class:`ScriptedInputs` source inside a :class:`~cosim.system.System`, so
the component is exercised through exactly the call sequence the master uses.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .component import Component
from .ports import Causality, Port
from .result import Result
from .system import System

__all__ = ["ScriptedInputs", "run_isolated"]

Signal = float | np.ndarray | Callable[[float], Any]


class ScriptedInputs(Component):
    """Outputs given as functions of time (or constants), one per driven input.

    Outputs at t_n equal ``f(t_n)``: they are state outputs, refreshed at the end of each
    step for the next communication point.
    """

    def __init__(self, signals: Mapping[str, Signal], ports: Mapping[str, Port]):
        self._signals = dict(signals)
        self._ports = {
            name: Port(
                name=name,
                causality=Causality.OUTPUT,
                type=ports[name].type,
                unit=ports[name].unit,
                start=ports[name].start,
                description=f"scripted {name}",
                shape=ports[name].shape,
                depends_on=(),
            )
            for name in signals
        }
        self._values: dict[str, Any] = {}

    @property
    def ports(self) -> dict[str, Port]:
        return dict(self._ports)

    @property
    def parameters(self) -> dict[str, Any]:
        return {}

    def _eval(self, t: float) -> None:
        for name, sig in self._signals.items():
            v = sig(t) if callable(sig) else sig
            self._values[name] = np.array(v, dtype=float) if self._ports[name].shape else v

    def setup(self, start_time: float = 0.0) -> None:
        self._t0 = float(start_time)
        self._eval(start_time)

    def do_step(self, t: float, h: float) -> None:
        # the next point as the master computes it, t0 + (n+1)*h (t + h differs in the last bits)
        self._eval(self._t0 + (round((t - self._t0) / h) + 1) * h)

    def make_getter(self, names: Sequence[str]) -> Callable[[], list[Any]]:
        vals = self._values
        return lambda: [vals[n].copy() if isinstance(vals[n], np.ndarray) else vals[n] for n in names]

    def make_setter(self, names: Sequence[str]) -> Callable[[Sequence[Any]], None]:
        raise KeyError("ScriptedInputs has no inputs")


def run_isolated(
    component: Component,
    *,
    step: float,
    stop_time: float,
    inputs: Mapping[str, Signal] | None = None,
    record: Sequence[str] | None = None,
    name: str = "dut",
    **run_options: Any,
) -> Result:
    """Run ``component`` alone with scripted ``inputs``; record its ports (default: all outputs).

    Result names are ``"<name>.<port>"``; scripted inputs are recorded as ``"<name>.<input>"``
    too when ``record`` asks for them.
    """
    inputs = dict(inputs or {})
    ports = component.ports
    known = [n for n, p in ports.items() if p.causality is Causality.INPUT]
    unknown = [n for n in inputs if n not in known]
    if unknown:
        from .errors import WiringError
        from .system import _did_you_mean

        raise WiringError([f"{name}.{n}: {type(component).__name__} has no input {n!r}{_did_you_mean(n, known)}"
                           for n in unknown])
    system = System(f"isolated_{name}")
    system.add(name, component)
    if inputs:
        system.add("script", ScriptedInputs(inputs, component.ports))
        for port in inputs:
            system.connect(f"script.{port}", f"{name}.{port}")
    if record is None:
        record = [f"{name}.*"]
    return system.run(stop_time, step, record=record, **run_options)
