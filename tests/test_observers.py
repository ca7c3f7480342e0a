"""Observers watch the run through on_start / on_step / on_stop / on_end; algorithms are pluggable;
a component ends a run cleanly by raising StopRequested."""

from __future__ import annotations

import numpy as np
import pytest

from cosim import Component, System, component, input_port, output_port
from cosim.algorithm import GaussSeidel, Jacobi
from cosim.errors import ComponentError, ParameterError, StopRequested
from cosim.observers import Observer, ResultRecorder
from cosim.scenario import Scenario
from tests.test_master import Clock, Double, Faulty, Probe


class Log(Observer):
    """Records every call and, at each point, the clock's output read through its getter."""

    def __init__(self) -> None:
        self.calls: list[tuple] = []

    def on_start(self, run):
        self.calls.append(("start", run.system, run.n_steps, run.step, run.metadata["status"]))
        self.get = run.components["clock"].make_getter(["y"])

    def on_step(self, n, t):
        self.calls.append(("step", n, t, self.get()[0]))

    def on_stop(self, n, t):
        self.calls.append(("stop", n, t, self.get()[0]))

    def on_end(self, status, metadata):
        self.calls.append(("end", status, metadata["status"]))


def clock_system() -> System:
    s = System("obs")
    s.add("clock", Clock())
    return s


def test_observer_call_sequence_and_values_at_each_point():
    log = Log()
    r = clock_system().run(1.0, 0.25, observers=[log], record=["clock.y"])
    assert log.calls[0] == ("start", "obs", 4, 0.25, "running")
    steps = [c for c in log.calls if c[0] == "step"]
    # every point t_n = n*h, n = 0..4, with the output consistent at t_n
    assert steps == [("step", n, n * 0.25, n * 0.25) for n in range(5)]
    assert log.calls[-1] == ("end", "completed", "completed")
    np.testing.assert_array_equal(r["clock.y"], r.time)


def test_observers_hear_of_failures_and_interrupts():
    for kind, status in (("error", "failed"), ("interrupt", "interrupted")):
        s = System("f")
        s.add("f", Faulty(fail_at=3, kind=kind))
        log = Log.__new__(Log)
        log.calls = []
        log.on_start = lambda run, log=log: log.calls.append("start")  # no clock here
        log.on_step = lambda n, t, log=log: log.calls.append(n)
        if kind == "error":
            with pytest.raises(ComponentError):
                s.run(1.0, 0.1, observers=[log])
        else:
            with pytest.warns(RuntimeWarning, match="interrupted"):
                s.run(1.0, 0.1, observers=[log])
        assert log.calls == ["start", 0, 1, 2, ("end", status, status)]


def test_recorder_is_an_observer_like_any_other():
    # a second recorder passed as an observer records the same rows as the built-in one
    extra = ResultRecorder(["clock.y"], every=2)
    r = clock_system().run(1.0, 0.125, record=["clock.y"], observers=[extra])
    mine = extra.result()
    np.testing.assert_array_equal(mine.time, r.time[::2])
    np.testing.assert_array_equal(mine["clock.y"], r["clock.y"][::2])
    assert mine.status == "completed"


def test_algorithm_instances_and_names_are_equivalent_and_bad_ones_refused():
    def chain() -> tuple[System, Probe]:
        s = System("chain")
        s.add("clock", Clock())
        s.add("dbl", Double())
        p = s.add("probe", Probe())
        s.connect("clock.y", "dbl.u")
        s.connect("dbl.y", "probe.u")
        return s, p

    seen = {}
    for scheme in ("jacobi", Jacobi(), "gauss-seidel", GaussSeidel()):
        s, p = chain()
        s.run(0.1, 0.01, scheme=scheme, record=[])
        seen.setdefault(getattr(scheme, "name", scheme), []).append(p.seen)
    for runs in seen.values():
        assert runs[0] == runs[1]
    # Jacobi: probe sees 2 t_n; Gauss-Seidel: clock and dbl before it, so 2 t_{n+1}
    assert seen["jacobi"][0][3] == pytest.approx(0.06) and seen["gauss-seidel"][0][3] == pytest.approx(0.08)
    with pytest.raises(ParameterError, match="scheme=42; use one of jacobi, gauss-seidel or an Algorithm"):
        chain()[0].run(0.1, 0.01, scheme=42)


# ---------------------------------------------------------------- StopRequested
@component
class Stair(Component):
    """A counter that steps up by one every second and asks to stop at t = 9 s, like the
    Modelica Reference FMU ``Stair`` (whose run in fmpy ends at t = 9 s with counter 9)."""

    counter: float = output_port(0.0, unit="1")
    refuse: bool = False  # ask to stop instead of taking the step to 9 s

    def setup(self, start_time=0.0):
        super().setup(start_time)
        self.t0 = start_time

    def do_step(self, t, h):
        t_next = self.t0 + (round((t - self.t0) / h) + 1) * h
        if self.refuse and t_next >= 9.0 - 1e-12:
            raise StopRequested("end of stairs", time=None)
        self.counter = float(np.floor(t_next + 1e-9))
        if t_next >= 9.0 - 1e-12:
            raise StopRequested("end of stairs", time=t_next)


def stair_system(refuse: bool = False) -> System:
    s = System("stairs")
    st = s.add("stair", Stair())
    st.refuse = refuse
    s.add("clock", Clock())
    s.add("dbl", Double())
    s.connect("clock.y", "dbl.u")
    return s


@pytest.mark.parametrize("scheme", ["jacobi", "gauss-seidel"])
def test_a_component_that_asks_to_stop_ends_the_run_cleanly_keeping_the_last_row(tmp_path, scheme):
    out = tmp_path / "stairs.npz"
    r = stair_system().run(20.0, 0.5, scheme=scheme, output=str(out))  # no exception
    assert r.status == "terminated by stair: end of stairs"
    assert r.metadata["terminated_at"] == 9.0
    # every point 0, 0.5, ..., 9 s, the last included, all components at t = 9 s
    np.testing.assert_array_equal(r.time, np.arange(19) * 0.5)
    assert r["stair.counter"][-1] == 9.0 and r["stair.counter"][-2] == 8.0
    np.testing.assert_array_equal(r["clock.y"], r.time)
    np.testing.assert_array_equal(r["dbl.y"], 2 * r.time)  # propagated at the last point too
    from cosim import Result

    saved = Result.load(out)
    assert saved.status == r.status and len(saved.time) == 19


def test_stop_keeps_the_last_row_whatever_the_sampling_and_a_refused_step_ends_before_it():
    r = stair_system().run(20.0, 0.5, record_every=4)
    np.testing.assert_array_equal(r.time, [0, 2, 4, 6, 8, 9])
    assert r["stair.counter"][-1] == 9.0
    # refused: the step to 9 s was not taken, so the run ends at the last point before it
    r = stair_system(refuse=True).run(20.0, 0.5)
    assert r.status == "terminated by stair: end of stairs" and r.metadata["terminated_at"] == 8.5
    assert r.time[-1] == 8.5 and r["stair.counter"][-1] == 8.0


def _stairs(**_: object) -> System:
    return stair_system()


#: a scenario the CLI test names by its module:attribute spec
STAIRS = Scenario(name="stairs", description="Stair-like stop at 9 s", build=_stairs, stop_time=20.0, step=0.5)


def test_cli_reports_a_terminated_run_as_a_clean_end(tmp_path, capsys):
    from cosim.cli import main

    assert main(["run", "tests.test_observers:STAIRS", "-o", str(tmp_path / "s.npz"), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "cosim: terminated by stair: end of stairs: 19 points" in out
