"""A small native component with array ports, exported by the FMU tests (imports only the core)."""

from __future__ import annotations

import numpy as np

from cosim.component import Component, component
from cosim.ports import input_port, output_port, parameter, positive


@component
class WeightedIntegrator(Component):
    """y = g * w * u (direct feedthrough), s' = w * u integrated explicitly (state)."""

    description = "Element-wise weighted gain and integrator on 3-vectors"

    g: float = parameter(2.0, unit="1", description="gain", validator=positive)
    w: np.ndarray = parameter(np.array([1.0, 0.5, -0.25]), shape=(3,), unit="1", description="weights")
    u: np.ndarray = input_port(0.0, shape=(3,), description="input vector (any unit)")
    y: np.ndarray = output_port(0.0, shape=(3,), description="weighted gain", depends_on=("u",))
    s: np.ndarray = output_port(0.0, shape=(3,), unit="s", description="integral of w*u (unit of u times s)")
    total: float = output_port(0.0, description="sum of y", depends_on=("u",))

    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        self.w = np.asarray(self.w, dtype=float)

    def evaluate(self) -> None:
        self.y[...] = self.g * self.w * self.u
        self.total = float(np.sum(self.y))

    def do_step(self, t: float, h: float) -> None:
        self.s[...] = self.s + h * (self.w * self.u)


@component
class Counter(Component):
    """Integer and Boolean ports: counts the steps taken while ``enable`` is set."""

    description = "Counts enabled steps; flags when the count reaches n_max"

    n_max: int = parameter(5, description="count at which `full` is set", type="Integer")
    enable: bool = input_port(True, description="count while true", type="Boolean")
    gain: float = input_port(1.0, unit="1", description="scales the Real output")
    count: int = output_port(0, description="enabled steps so far", type="Integer")
    full: bool = output_port(False, description="count >= n_max", type="Boolean")
    scaled: float = output_port(0.0, unit="1", description="gain * count", depends_on=("gain",))
    active: bool = output_port(False, description="enable and not full", type="Boolean", depends_on=("enable",))

    def evaluate(self) -> None:
        self.scaled = self.gain * self.count
        self.active = bool(self.enable) and not self.full

    def do_step(self, t: float, h: float) -> None:
        if self.enable:
            self.count += 1
        self.full = self.count >= self.n_max
