"""Test-only scenario for the sweep tests: the two-mass oscillator plus a part that fails.

``fault`` counts its steps and, at step ``fail_at``, raises an error (``mode="error"``),
a ``KeyboardInterrupt`` (``"interrupt"``: Ctrl-C) or ends its process at once
(``"exit"``: a killed worker).  With ``COSIM_SWEEP_TEST_DISARM=1`` in the environment it
never fires, so that a re-run of the same cases (same parameters, same case keys) can
complete: how the tests stand for "the cause of the interruption has gone".  Module level,
so Dask workers import it by name.
"""

from __future__ import annotations

import os

from cosim.component import Component, component
from cosim.ports import local_port, output_port, parameter
from cosim.scenario import Scenario
from scenarios import two_mass

DISARM = "COSIM_SWEEP_TEST_DISARM"


@component
class Fault(Component):
    fail_at: int = parameter(-1, unit="1", description="step at which to fail (-1: never)")
    mode: str = parameter("error", description="error | interrupt | exit")
    steps: float = output_port(0.0, unit="1", description="steps taken")
    n: int = local_port(0)

    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        self.n = 0

    def do_step(self, t: float, h: float) -> None:
        self.n += 1
        self.steps = float(self.n)
        if self.n != self.fail_at or os.environ.get(DISARM) == "1":
            return
        if self.mode == "interrupt":
            raise KeyboardInterrupt
        if self.mode == "exit":
            os._exit(3)
        raise RuntimeError(f"fault injected at step {self.n}")


def build(k: float = 100.0, m_b: float = 2.0):
    system = two_mass.build(k=k, m_b=m_b)
    system.add("fault", Fault())
    return system


SCENARIO = Scenario(
    name="two_mass_fault",
    description="two-mass oscillator with a part that fails on request (sweep tests)",
    build=build,
    stop_time=0.5,
    step=1e-3,
    record=["a.*", "b.*", "spring.*", "fault.*"],
    key_numbers=two_mass.key_numbers,
    options={"k": 100.0, "m_b": 2.0},
)
