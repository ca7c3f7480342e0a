"""Component.select_outputs: the master tells each component, once, which outputs the run reads.

The test component skips its energy and work bookkeeping when those outputs are not read
(and then shows NaN there), as the contract allows; what it computes when they are read is
checked against the work-energy theorem, which its update satisfies exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim import Component, ComponentError, ParameterError, System, component, input_port, output_port, parameter
from cosim.master import outputs_read
from cosim.observers import Observer


@component
class Push(Component):
    """A constant force (a state output: no feedthrough)."""

    F0: float = parameter(3.0, unit="N")
    F: float = output_port(0.0, unit="N")

    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        self.F = self.F0

    def do_step(self, t: float, h: float) -> None:
        pass


@component
class Mass(Component):
    """A free mass under the force F.  Velocity by the force's impulse, position by the mean
    velocity of the step: for a force constant over the step the work F (x_{n+1} - x_n)
    equals the change of 0.5 m v^2 exactly, so W_F = E_kin when both start at rest."""

    m: float = parameter(2.0, unit="kg")
    F: float = input_port(0.0, unit="N")
    x: float = output_port(0.0, unit="m")
    v: float = output_port(0.0, unit="m/s")
    E_kin: float = output_port(0.0, unit="J")
    W_F: float = output_port(0.0, unit="J")

    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        self.calls: list[tuple] = [("setup",)]
        self.selected: frozenset[str] | None = None
        self.bookkeeping = 0  # steps that computed E_kin or W_F

    def select_outputs(self, names: frozenset[str] | None) -> None:
        self.calls.append(("select_outputs", names))
        self.selected = names
        # skipped outputs read NaN from the start, never a stale value
        for name in ("E_kin", "W_F"):
            if not self._wants(name):
                setattr(self, name, math.nan)

    def _wants(self, name: str) -> bool:
        return self.selected is None or name in self.selected

    def initialise(self) -> None:
        self.calls.append(("initialise",))

    def do_step(self, t: float, h: float) -> None:
        if ("do_step",) not in self.calls:  # the first one
            self.calls.append(("do_step",))
        x0 = self.x
        v1 = self.v + h * self.F / self.m
        self.x = x0 + h * 0.5 * (self.v + v1)
        self.v = v1
        if self._wants("W_F"):
            self.W_F += self.F * (self.x - x0)
            self.bookkeeping += 1
        if self._wants("E_kin"):
            self.E_kin = 0.5 * self.m * v1 * v1
            self.bookkeeping += 1


class Wants(Observer):
    """An observer that reads outputs itself and says which (``outputs``)."""

    def __init__(self, outputs):
        self.outputs = outputs


def pushed() -> System:
    s = System("pushed")
    s.add("push", Push())
    s.add("mass", Mass())
    s.connect("push.F", "mass.F")
    return s


def test_master_selects_connected_recorded_and_observed_outputs_once_between_setup_and_initialise():
    s = pushed()
    s.run(0.01, 1e-3, record=["mass.x", "mass.E_*", "mass.F"], observers=[Wants(["mass.v"])], progress=False)
    mass = s.components["mass"]
    # connected source, recorded outputs (pattern resolved; the recorded input is no output),
    # observed output; W_F is read by nobody
    assert mass.calls[:4] == [("setup",), ("select_outputs", frozenset({"x", "E_kin", "v"})), ("initialise",),
                              ("do_step",)]
    assert sum(c[0] == "select_outputs" for c in mass.calls) == 1
    assert outputs_read(s, ["mass.x"], [])["push"] == frozenset({"F"})
    assert math.isnan(mass.W_F)


def test_default_recording_selects_every_scalar_output_and_star_selects_all():
    s = pushed()
    assert outputs_read(s, None, []) == {"push": frozenset({"F"}), "mass": frozenset({"x", "v", "E_kin", "W_F"})}
    everything = outputs_read(s, [], [Wants("*")])
    assert everything == {"push": frozenset({"F"}), "mass": frozenset({"x", "v", "E_kin", "W_F"})}
    assert outputs_read(s, [], [Wants(["*"])]) == everything
    assert outputs_read(s, [], [Observer()]) == {"push": frozenset({"F"}), "mass": frozenset()}


def test_skipped_bookkeeping_reads_nan_and_changes_no_selected_output():
    h, stop = 1e-3, 0.2
    full = pushed()
    r_full = full.run(stop, h, record=["mass.*"], progress=False)
    lean = pushed()
    r_lean = lean.run(stop, h, record=["mass.x", "mass.v"], progress=False)
    np.testing.assert_array_equal(r_lean["mass.x"], r_full["mass.x"])
    np.testing.assert_array_equal(r_lean["mass.v"], r_full["mass.v"])
    m_lean = lean.components["mass"]
    assert m_lean.bookkeeping == 0 and math.isnan(m_lean.W_F) and math.isnan(m_lean.E_kin)
    assert math.isnan(m_lean.get("E_kin"))
    # what the full run computed: work-energy theorem W_F = 0.5 m v^2, and x = F t^2 / (2 m)
    W, E = r_full["mass.W_F"], r_full["mass.E_kin"]
    np.testing.assert_allclose(W, E, rtol=1e-12, atol=1e-15)
    t = r_full.time
    np.testing.assert_allclose(r_full["mass.x"], 3.0 * t**2 / (2 * 2.0), rtol=1e-12, atol=1e-15)
    assert full.components["mass"].bookkeeping == 2 * round(stop / h)


def test_outside_the_master_nothing_is_selected_and_the_default_is_a_no_op():
    mass = Mass()
    mass.setup(0.0)
    mass.F = 2.0
    mass.do_step(0.0, 0.1)
    assert mass.selected is None and mass.bookkeeping == 2 and mass.W_F == pytest.approx(mass.E_kin, rel=1e-14)
    push = Push()
    push.setup(0.0)
    before = dict(vars(push))
    assert push.select_outputs(frozenset()) is None
    assert vars(push) == before
    from cosim.fmi.component import FMUComponent

    assert FMUComponent.select_outputs is Component.select_outputs  # FMU-backed: the no-op


def test_an_observer_asking_for_an_unknown_output_is_refused_before_the_run():
    s = pushed()
    with pytest.raises(ParameterError, match=r"'mass\.nope' is not an output port.*mass\.E_kin"):
        s.run(0.01, 1e-3, observers=[Wants(["mass.nope", "mass.v"])], progress=False)
    assert s.components["mass"].calls == [("setup",)]  # refused before any selection


@component
class Refuses(Mass):
    def select_outputs(self, names):
        raise RuntimeError("cannot skip")

    def terminate(self):
        self.terminated = True


def test_a_failing_select_outputs_names_the_component_and_terminates_what_was_set_up():
    s = System("refused")
    s.add("push", Push())
    s.add("mass", Refuses())
    s.connect("push.F", "mass.F")
    with pytest.raises(ComponentError, match=r"mass.*select_outputs failed: RuntimeError: cannot skip"):
        s.run(0.01, 1e-3, progress=False)
    assert s.components["mass"].terminated
