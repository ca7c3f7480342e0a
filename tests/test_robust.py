"""Bad input gets a named error before any work; a failing component at any phase ends the
run with what was recorded.  One test per class of defect found by fuzzing (see
docs/robustness.md); the property-based suite (tests/test_properties.py) covers the classes."""

from __future__ import annotations

import math
import warnings

import attrs
import numpy as np
import pytest

from components.hammer import Hammer
from components.oscillator import Mass, SpringDamper
from components.pile import Pile
from cosim.cli import main
from cosim.component import Component, component
from cosim.errors import ComponentError, ParameterError, StepSizeWarning
from cosim.ports import declared_range, input_port, output_port
from cosim.system import StepLimit, System

TWO_MASS = "scenarios.two_mass:SCENARIO"


# ---------------------------------------------------------------- one coercion rule
@pytest.mark.parametrize("text,value", [("false", False), ("False", False), ("0", False), ("no", False),
                                        ("TRUE", True), ("1", True), ("Yes", True)])
def test_boolean_parameters_mean_what_the_word_says(text, value):
    assert Hammer(rigid_ram=text).rigid_ram is value
    assert Pile(buoyancy=text).buoyancy is value


@pytest.mark.parametrize("bad", [None, "maybe", "", 2, 0.5, [True]])
def test_boolean_parameters_refuse_anything_else(bad):
    with pytest.raises(ParameterError, match=r"Pile: parameter 'buoyancy' = .* True or False"):
        Pile(buoyancy=bad)


def test_rigid_ram_false_as_text_runs_the_elastic_ram():
    # bool("false") is True: the old behaviour ran a rigid ram
    elastic, from_text = Hammer(), Hammer(rigid_ram="false")
    for h in (elastic, from_text):
        h.setup(0.0)
    assert from_text.model.n == elastic.model.n and not from_text.rigid_ram


def test_numbers_from_numeric_strings_are_stored_as_numbers():
    h = Hammer(E_blow="24e3", substeps="2")
    assert h.E_blow == 24e3 and type(h.E_blow) is float and h.substeps == 2 and type(h.substeps) is int
    h = Hammer()
    h.E_blow = "12e3"  # assigned directly: coerced when setup validates
    h.setup(0.0)
    assert h.E_blow == 12e3 and type(h.E_blow) is float


@pytest.mark.parametrize("bad", ["abc", None, "", [1.0], True])
def test_non_numbers_are_named(bad):
    with pytest.raises(ParameterError, match=r"Hammer: parameter 'alpha' = .* rad is invalid; expected a real number"):
        Hammer(alpha=bad)


@pytest.mark.parametrize("bad,shape", [(5.0, r"\(\)"), ([1.0, 2.0], r"\(2,\)"), ([[1.0, 2.0, 3.0]], r"\(1, 3\)")])
def test_array_parameters_need_their_declared_shape(bad, shape):
    # a scalar used to broadcast to three gauges at 5 m; two gauges failed inside the step
    with pytest.raises(ParameterError, match=rf"Pile: parameter 'gauge_depths' .* shape \(3,\) \(got shape {shape}\)"):
        Pile(gauge_depths=bad)
    p = Pile()
    with pytest.raises(ParameterError, match="gauge_depths"):
        p.set("gauge_depths", bad)


def test_poisson_ratio_one_rule_for_hammer_and_pile():
    rules = {declared_range(attrs.fields_dict(c)["nu"]) for c in (Hammer, Pile)}
    assert len(rules) == 1
    (rule,) = rules
    assert rule.low == 0.0 and rule.high == 0.5 and rule.high_open
    for cls in (Hammer, Pile):
        with pytest.raises(ParameterError, match=r"'nu' = 5.0 1 is invalid; expected a value in \[0, 0.5\)"):
            cls(nu=5)
        with pytest.raises(ParameterError, match="'nu' = 0.5"):
            cls(nu=0.5)


@pytest.mark.parametrize("kw,name", [(dict(m_anvil=1e-300), "m_anvil"), (dict(rho=1e300), "rho"),
                                     (dict(E=1e300), "E"), (dict(E_blow=1e300), "E_blow")])
def test_physically_absurd_values_are_refused_with_the_range(kw, name):
    with pytest.raises(ParameterError, match=rf"parameter '{name}' = .* expected a value in"):
        Hammer(**kw)


def test_pile_density_range_too():
    with pytest.raises(ParameterError, match=r"Pile: parameter 'rho' = 1e\+300 kg/m3 .* \[1, 100000\]"):
        Pile(rho=1e300)


@pytest.mark.parametrize("cls,dz,figure", [(Hammer, 1e-300, "more than 1000 PB"), (Hammer, 0.002, "about 3.08 GB"),
                                           (Pile, 1e-300, "more than 1000 PB"), (Pile, 1e-5, "about 7.56 GB")])
def test_tiny_grid_steps_are_refused_with_the_memory_figure_before_allocation(cls, dz, figure):
    with pytest.raises(ParameterError, match=rf"'dz' = {dz!r} m .* would need {figure} of memory, above the "
                                             r"limit of 2 GB"):
        cls(dz=dz)


def test_memory_limit_is_configurable(monkeypatch):
    Hammer(dz=0.01)  # 1.6e3 nodes, about 0.1 GB: fine under 2 GB
    monkeypatch.setenv("PILECOSIM_MEMORY_LIMIT", "1e7")
    with pytest.raises(ParameterError, match=r"'dz' = 0.01 m .* limit of 10 MB"):
        Hammer(dz=0.01)


# ---------------------------------------------------------------- run arguments
def _two_mass() -> System:
    from scenarios.two_mass import build

    return build()


@pytest.mark.parametrize("kw,match", [
    (dict(stop_time=float("nan")), "stop_time=nan s; use a finite number"),
    (dict(stop_time=float("inf")), "stop_time=inf s; use a finite number"),
    (dict(stop_time=1e300), r"1e\+303 steps, more than 1e\+09"),
    (dict(stop_time="abc"), "stop_time='abc' is not a number"),
    (dict(step=0), "step=0 s; use a finite step > 0"),
    (dict(step=True), "step=True is not a number"),
    (dict(record=[None]), r"record entries \[None\] are not port names"),
    (dict(record=5), "record=5; use a list of port names"),
    (dict(record_every=True), "record_every=True; use a whole number"),
])
def test_run_arguments_are_checked_by_name(kw, match):
    args = dict(stop_time=0.01, step=1e-3) | kw
    with pytest.raises(ParameterError, match=match):
        _two_mass().run(args.pop("stop_time"), args.pop("step"), **args)


def test_numeric_strings_as_run_arguments_follow_the_parameter_rule():
    r = _two_mass().run("0.01", "1e-3", progress=False)
    assert r.status == "completed" and len(r.time) == 11


def test_step_limit_from_the_parameters_after_they_were_changed():
    system = _two_mass()
    # a limit that reads the components (what a scenario registers as a callable)
    system.step_limits.append(StepLimit(
        lambda s: 2.0 / math.sqrt(s["spring"].k * (1 / s["a"].m + 1 / s["b"].m)),
        lambda s: "omega h < 2 for the current masses"))
    system.set_parameter("a.m", 2.4975e-5)  # omega h = 2.001 at h = 1 ms
    with pytest.warns(StepSizeWarning, match=r"above the stability limit 0.000999\d* s: omega h < 2"):
        system.run(0.01, 1e-3, progress=False)


def test_in_memory_recording_above_the_memory_bound_is_refused_before_the_run(monkeypatch, tmp_path):
    monkeypatch.setenv("PILECOSIM_MEMORY_LIMIT", "1e5")
    with pytest.raises(ParameterError, match=r"recording 2001 points x 8 values .*output='result.h5'"):
        _two_mass().run(2.0, 1e-3, progress=False)
    r = _two_mass().run(2.0, 1e-3, progress=False, output=str(tmp_path / "r.h5"))  # streamed: fine
    assert r.status == "completed" and len(r.time) == 2001


# ---------------------------------------------------------------- any phase, any exception
@component
class Faulty(Component):
    """A mass-less counter that raises ``what`` in phase ``phase`` (at step ``at``)."""

    F: float = input_port(0.0, unit="N")
    x: float = output_port(0.0, unit="m")

    def __init__(self, phase: str, what: BaseException, at: int = 3):
        self.__attrs_init__()
        self.phase, self.what, self.at, self.n = phase, what, at, 0

    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        if self.phase == "setup":
            raise self.what

    def initialise(self) -> None:
        if self.phase == "initialise":
            raise self.what

    def do_step(self, t: float, h: float) -> None:
        self.n += 1
        self.x = float(self.n)
        if self.phase == "step" and self.n == self.at:
            raise self.what

    def terminate(self) -> None:
        if self.phase == "terminate":
            raise self.what


def _faulty(phase: str, what: BaseException) -> System:
    s = System("faulty")
    s.add("f", Faulty(phase, what))
    s.leave_free("f.F", reason="test")
    return s


@pytest.mark.parametrize("what", [SystemExit(3), RuntimeError("boom"), ZeroDivisionError("x")])
def test_an_exception_in_a_step_ends_the_run_keeping_the_rows(what, tmp_path):
    with pytest.raises(ComponentError) as info:
        _faulty("step", what).run(0.01, 1e-3, progress=False, output=str(tmp_path / "r.h5"))
    exc = info.value
    assert exc.component == "f" and type(what).__name__ in str(exc) and exc.time == pytest.approx(2e-3)
    assert exc.result.status == "failed" and list(exc.result["f.x"]) == [0.0, 1.0, 2.0]
    from cosim.result import Result

    saved = Result.load(tmp_path / "r.h5")
    assert saved.status == "failed" and list(saved["f.x"]) == [0.0, 1.0, 2.0]


@pytest.mark.parametrize("phase", ["setup", "initialise"])
def test_system_exit_before_the_first_step_is_a_component_error(phase):
    with pytest.raises(ComponentError, match=rf"component 'f'.*{phase} failed: SystemExit: 3"):
        _faulty(phase, SystemExit(3)).run(0.01, 1e-3, progress=False)


def test_system_exit_in_terminate_is_a_warning_and_the_result_is_kept():
    with pytest.warns(RuntimeWarning, match="f: terminate failed: SystemExit: 3"):
        r = _faulty("terminate", SystemExit(3)).run(0.01, 1e-3, progress=False)
    assert r.status == "completed" and len(r.time) == 11


def test_ctrl_c_in_a_step_keeps_the_rows_and_says_interrupted(tmp_path):
    with pytest.warns(RuntimeWarning, match="run interrupted at t = 0.002 s"):
        r = _faulty("step", KeyboardInterrupt()).run(0.01, 1e-3, progress=False, output=str(tmp_path / "r.npz"))
    assert r.status == "interrupted" and list(r["f.x"]) == [0.0, 1.0, 2.0]
    from cosim.result import Result

    assert Result.load(tmp_path / "r.npz").status == "interrupted"


def test_ctrl_c_in_setup_propagates_after_cleanup():
    with pytest.raises(KeyboardInterrupt):
        _faulty("setup", KeyboardInterrupt()).run(0.01, 1e-3, progress=False)


# ---------------------------------------------------------------- command line
def _run(tmp_path, *extra):
    return main(["run", TWO_MASS, "--stop", "0.01", "--no-plot", "--no-progress", *extra])


def test_cli_scenario_options_follow_the_boolean_rule(tmp_path, capsys):
    assert _run(tmp_path, "-p", "monolithic=no", "-o", str(tmp_path / "r.npz")) == 0
    from cosim.result import Result

    assert "a.x" in Result.load(tmp_path / "r.npz")  # the split model, not the monolithic one
    assert _run(tmp_path, "-p", "monolithic=maybe", "-o", str(tmp_path / "r.npz")) == 2
    assert "option monolithic='maybe' is invalid; expected True or False" in capsys.readouterr().err


@pytest.mark.parametrize("args,match", [
    (["--step", "0"], "step=0.0 s; use a finite step > 0"),
    (["--stop", "nan"], "stop_time=nan s; use a finite number"),
])
def test_cli_run_arguments_one_line(tmp_path, capsys, args, match):
    assert main(["run", TWO_MASS, "--no-plot", "--no-progress", "-o", str(tmp_path / "r.h5"), *args]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_cli_output_paths_are_checked_before_the_run(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("")
    assert _run(tmp_path, "-o", str(afile / "x.npz")) == 2
    err = capsys.readouterr()
    assert f"{afile} is a file, not a directory; nothing was run" in err.err and "running" not in err.out
    assert main(["run", TWO_MASS, "--stop", "0.01", "--no-progress", "-o", str(tmp_path / "r.h5"),
                 "--plot-dir", str(afile / "plots")]) == 2
    assert "--plot-dir" in capsys.readouterr().err
    assert main(["export", "components.oscillator:Mass", "-o", str(afile / "m.fmu")]) == 2
    assert "nothing was exported" in capsys.readouterr().err


@pytest.mark.parametrize("target", ["os:getcwd", "os:path", "cosim.errors:CosimError"])
def test_cli_inspect_of_a_non_component_is_one_line(capsys, target):
    with pytest.raises(SystemExit, match="is not a component class"):
        main(["inspect", target])
    assert "Traceback" not in capsys.readouterr().err


def test_cli_unexpected_error_is_one_line(tmp_path, capsys, monkeypatch):
    import cosim.cli as cli

    def boom(args):
        raise RuntimeError("disk on fire\nsecond line")

    monkeypatch.setattr(cli, "cmd_list", boom)
    assert main(["list"]) == 1
    err = capsys.readouterr().err
    assert err.strip() == "cosim: list failed: RuntimeError: disk on fire (COSIM_DEBUG=1 shows the traceback)"


def test_boolean_inputs_follow_the_parameters_rule():
    """Setting a Boolean input takes the rule of Boolean parameters, never bool() of anything."""
    from cosim import Component, component, input_port

    @component
    class Switch(Component):
        on: bool = input_port(False)

    s = Switch()
    s.set("on", "false")
    assert s.on is False
    s.set("on", "YES")
    assert s.on is True
    s.set("on", 0)
    assert s.on is False
    with pytest.raises(ValueError, match=r"on = 'maybe': expected a Boolean"):
        s.set("on", "maybe")


def test_pile_setup_memory_is_linear_in_the_nodes_and_within_the_memory_check():
    """The memory check estimates BYTES_PER_NODE per node; the pile's set-up peak (traced)
    stays under it and doubles with the node count (the band helpers once made the sparse
    matrices dense: 51 kB per node at 6,300 nodes, growing with n)."""
    import tracemalloc

    from components.pile import Pile
    from structural.mesh1d import BYTES_PER_NODE

    Pile(dz=0.5).setup()  # imports and compiled kernels loaded outside the trace
    peaks = []
    for dz in (0.02, 0.01):
        pile = Pile(dz=dz)
        tracemalloc.start()
        try:
            pile.setup()
            peaks.append((tracemalloc.get_traced_memory()[1], pile.model.n_nodes))
        finally:
            tracemalloc.stop()
    (p1, n1), (p2, n2) = peaks
    assert p2 / n2 < BYTES_PER_NODE and p1 / n1 < BYTES_PER_NODE
    assert 1.6 < p2 / p1 < 2.4 and 1.9 < n2 / n1 < 2.1
