"""Master algorithm: time grid, propagation order, schemes, multi-rate, failures, results."""

import math

import numpy as np
import pytest

from cosim import Component, ComponentError, ParameterError, Result, System, component, input_port, output_port
from cosim import local_port, parameter
from cosim.system import StepSizeWarning
from cosim.testing import run_isolated
from scenarios import two_mass


@component
class Clock(Component):
    """State output equal to the time of the communication point."""

    y: float = output_port(0.0, unit="s")
    seen: list = None  # times passed to do_step

    def setup(self, start_time=0.0):
        super().setup(start_time)
        self.y = start_time
        self.t0 = start_time
        self.seen = []

    def do_step(self, t, h):
        # the next communication time, computed as the master does (t0 + n*h)
        self.seen.append(t)
        n_next = round((t - self.t0) / h) + 1
        self.y = self.t0 + n_next * h


@component
class Double(Component):
    u: float = input_port(0.0, unit="s")
    y: float = output_port(0.0, unit="s", depends_on=("u",))

    def evaluate(self):
        self.y = 2.0 * self.u

    def do_step(self, t, h):
        pass


@component
class Probe(Component):
    """Remembers the input it had at each step."""

    u: float = input_port(0.0, unit="s")
    last: float = local_port(0.0, unit="s")
    seen: list = None

    def setup(self, start_time=0.0):
        super().setup(start_time)
        self.seen = []

    def do_step(self, t, h):
        self.seen.append(self.u)
        self.last = self.u


@component
class Faulty(Component):
    fail_at: int = parameter(5, unit="1")
    kind: str = parameter("error")
    y: float = output_port(0.0, unit="m")
    n: int = local_port(0)

    def do_step(self, t, h):
        self.n += 1
        self.y = float(self.n)
        if self.n == self.fail_at:
            if self.kind == "error":
                raise RuntimeError("solver diverged")
            if self.kind == "nan":
                self.y = math.nan
            if self.kind == "interrupt":
                raise KeyboardInterrupt


def test_time_comes_from_integer_counter():
    s = System()
    clock = s.add("clock", Clock())
    s.run(0.1 + 1000 * 0.1, 0.1, start_time=0.1, record=["clock.y"])
    expected = [0.1 + n * 0.1 for n in range(1000)]
    assert clock.seen == expected
    summed = [0.1]
    for _ in range(999):
        summed.append(summed[-1] + 0.1)
    assert summed != expected  # the naive sum drifts: the test can tell the two apart


def test_stop_time_must_be_whole_number_of_steps():
    s = System()
    s.add("clock", Clock())
    with pytest.raises(ParameterError, match=r"not a whole number of steps.*use stop_time"):
        s.run(1.05, 0.1)
    with pytest.raises(ParameterError, match="step=-1"):
        s.run(1.0, -1)


def test_jacobi_inputs_see_outputs_at_same_instant_through_feedthrough():
    s = System()
    s.add("probe", Probe())  # added first: order must come from the graph, not from add order
    s.add("double", Double())
    s.add("clock", Clock())
    s.connect("clock.y", "double.u")
    s.connect("double.y", "probe.u")
    r = s.run(1.0, 0.01, record=["probe.u", "clock.y"])
    h = 0.01
    assert s["probe"].seen == [2.0 * (n * h) for n in range(100)]
    np.testing.assert_array_equal(r["probe.u"], 2.0 * r["clock.y"])


def test_gauss_seidel_sees_outputs_of_components_stepped_before():
    def build():
        s = System()
        s.add("clock", Clock())
        s.add("probe", Probe())
        s.connect("clock.y", "probe.u")
        return s

    s = build()
    s.run(0.1, 0.01, scheme="jacobi", record=[])
    assert s["probe"].seen == [n * 0.01 for n in range(10)]
    s = build()
    s.run(0.1, 0.01, scheme="gauss-seidel", record=[])
    assert s["probe"].seen == [(n + 1) * 0.01 for n in range(10)]
    with pytest.raises(ParameterError, match="scheme='rk4'"):
        build().run(0.1, 0.01, scheme="rk4")


@pytest.mark.parametrize("order, exact", [("hold", False), ("linear", True)])
def test_multirate_hold_and_linear_extrapolation(order, exact):
    h, m = 0.01, 4
    s = System()
    s.add("slow", Clock(), rate=m, extrapolation=order)
    s.add("probe", Probe())
    s.connect("slow.y", "probe.u")
    s.run(0.4, h, record=[])
    seen = np.array(s["probe"].seen)
    t = np.arange(40) * h
    assert s["slow"].seen == [n * h for n in range(0, 40, m)]
    if exact:  # a ramp is reconstructed exactly from the slow component's last two outputs
        np.testing.assert_allclose(seen, t, rtol=0, atol=1e-15)
    else:  # held at the slow component's latest output (it has stepped ahead to k*m*h)
        np.testing.assert_allclose(seen, -(-np.arange(40) // m) * m * h, rtol=1e-15)


def test_rate_must_divide_the_run():
    s = System()
    s.add("slow", Clock(), rate=3)
    with pytest.raises(ParameterError, match="rate 3 does not divide the 10 macro steps"):
        s.run(0.1, 0.01)


def test_component_error_names_component_time_and_cause_and_keeps_results(tmp_path):
    s = System()
    s.add("f", Faulty(fail_at=5))
    out = tmp_path / "partial.npz"
    with pytest.raises(ComponentError) as info:
        s.run(1.0, 0.1, output=str(out))
    err = info.value
    assert err.component == "f" and err.time == pytest.approx(0.4)
    assert "solver diverged" in str(err) and "'f'" in str(err) and "t = 0.4" in str(err)
    assert err.result.status == "failed"
    np.testing.assert_array_equal(err.result["f.y"], [0.0, 1.0, 2.0, 3.0, 4.0])
    saved = Result.load(out)
    np.testing.assert_array_equal(saved["f.y"], err.result["f.y"])


def test_non_finite_recorded_value_stops_the_run():
    s = System()
    s.add("f", Faulty(fail_at=3, kind="nan"))
    with pytest.raises(ComponentError, match=r"non-finite value.*f\.y") as info:
        s.run(1.0, 0.1)
    assert info.value.time == pytest.approx(0.3)
    y = info.value.result["f.y"]  # the rows before, and the offending row itself
    assert len(y) == 4 and np.isnan(y[-1]) and np.all(np.isfinite(y[:-1]))


def test_interrupted_run_returns_what_was_recorded(tmp_path):
    s = System()
    s.add("f", Faulty(fail_at=4, kind="interrupt"))
    out = tmp_path / "interrupted.npz"
    with pytest.warns(RuntimeWarning, match="interrupted"):
        r = s.run(1.0, 0.1, output=str(out))
    assert r.status == "interrupted"
    np.testing.assert_array_equal(r["f.y"], [0.0, 1.0, 2.0, 3.0])
    assert Result.load(out).status == "interrupted"


def test_step_limits_warn_and_component_limits_raise():
    s = two_mass.build(k=100.0)
    with pytest.warns(StepSizeWarning, match="omega\\*h < 2"):
        s.run(1.0, 0.2, record=[])
    mono = two_mass.build(k=100.0, monolithic=True)
    with pytest.raises(ParameterError, match=r"osc: communication step 0.2 s is above .* stable limit"):
        mono.run(1.0, 0.2)


def test_result_roundtrip_is_lossless(tmp_path):
    r = run_isolated(Clock(), step=0.1, stop_time=1.0)
    r.metadata["note"] = "x"
    r2 = Result.load(r.save(tmp_path / "r.npz"))
    assert r2.time.tobytes() == r.time.tobytes()
    assert r2["dut.y"].tobytes() == r["dut.y"].tobytes()
    assert r2.units == {"dut.y": "s"} and r2.metadata["note"] == "x"
    assert r2.metadata["scheme"] == "jacobi" and r2.metadata["step"] == 0.1
    assert "numpy" in r2.metadata["versions"]
    lines = (r.to_csv(tmp_path / "r.csv")).read_text().splitlines()
    assert lines[0] == "time,dut.y" and lines[1] == "s,s" and len(lines) == 2 + 11


def test_recording_every_k_and_bad_pattern():
    from cosim import WiringError

    s = System()
    s.add("clock", Clock())
    r = s.run(1.0, 0.1, record=["clock.*"], record_every=3)
    np.testing.assert_array_equal(r.time, [0 * 0.1, 3 * 0.1, 6 * 0.1, 9 * 0.1])
    s = System()
    s.add("clock", Clock())
    with pytest.raises(WiringError, match="'pile.\\*' matches no port"):
        s.run(1.0, 0.1, record=["pile.*"])


@component
class Vec3(Component):
    """Array state output y (= step count times [1, 2, 3]) and an array input it remembers."""

    u: np.ndarray = input_port(0.0, unit="m", shape=(3,))
    s: float = input_port(0.0, unit="m")
    y: np.ndarray = output_port(0.0, unit="m", shape=(3,))
    seen_u: list = None
    seen_s: list = None

    def setup(self, start_time=0.0):
        super().setup(start_time)
        self.seen_u, self.seen_s, self.k = [], [], 0

    def do_step(self, t, h):
        self.seen_u.append(self.u.copy())
        self.seen_s.append(self.s)
        self.k += 1
        self.y[...] = self.k * np.array([1.0, 2.0, 3.0])  # in place: the master must copy


def test_whole_and_element_wise_array_connections():
    s = System()
    s.add("a", Vec3())
    s.add("b", Vec3())
    s.add("m", Clock())
    s.connect("a.y", "b.u")  # whole array
    s.connect("a.y[2]", "b.s")  # one element to a scalar
    s.connect("b.y[0]", "a.u[1]")  # one element to one element
    with pytest.warns(UserWarning, match=r"a.u \(2 of 3 elements\), a.s"):
        r = s.run(0.05, 0.01, record=["a.y", "b.u", "a.u"])
    assert r["a.y"].shape == (6, 3)
    np.testing.assert_array_equal(r["b.u"], r["a.y"])  # recorded copies, not aliases
    np.testing.assert_array_equal(r["a.y"][:, 2], 3.0 * np.arange(6))
    assert s["b"].seen_s == [3.0 * k for k in range(5)]
    np.testing.assert_array_equal(r["a.u"][:, 1], np.arange(6) * 1.0)
    np.testing.assert_array_equal(r["a.u"][:, [0, 2]], 0.0)


def test_progress_bar_runs_to_the_end(capsys):
    s = System()
    s.add("clock", Clock())
    r = s.run(1.0, 0.001, progress=True, record=["clock.y"])
    assert r.status == "completed"
    assert "1.00k/1.00k" in capsys.readouterr().err


def test_to_dataframe_keeps_units():
    pytest.importorskip("pandas", reason="pandas is in the test extra")
    r = run_isolated(Clock(), step=0.1, stop_time=1.0)
    df = r.to_dataframe()
    assert df.index.name == "time [s]" and df.attrs["units"] == {"dut.y": "s"}
    np.testing.assert_array_equal(df["dut.y"].to_numpy(), r["dut.y"])


@component
class CountingClock(Clock):
    """Clock with an Integer state output as well (a mixed Real/Integer batch to one consumer)."""

    k: int = output_port(0)

    def do_step(self, t, h):
        super().do_step(t, h)
        self.k += 1


@component
class IntProbe(Probe):
    i: int = input_port(0)


def test_linear_extrapolation_survives_a_batch_with_an_integer_output():
    h, m = 0.01, 4
    s = System()
    s.add("slow", CountingClock(), rate=m, extrapolation="linear")
    s.add("probe", IntProbe())
    s.connect("slow.y", "probe.u")
    s.connect("slow.k", "probe.i")  # same source and target: transferred in one batch
    s.run(0.4, h, record=[])
    np.testing.assert_allclose(s["probe"].seen, np.arange(40) * h, rtol=0, atol=1e-15)


@component
class Settles(Component):
    """Moves its state output in initialise() (as a component settling to equilibrium does)."""

    y: float = output_port(0.0, unit="s")

    def initialise(self):
        self.y = 7.0

    def do_step(self, t, h):
        pass


@component
class InitProbe(Probe):
    def initialise(self):
        self.init_u = self.u


@pytest.mark.parametrize("order", ["hold", "linear"])
def test_initialise_sees_outputs_set_in_initialise_of_a_slow_component(order):
    s = System()
    s.add("slow", Settles(), rate=2, extrapolation=order)
    s.add("probe", InitProbe())
    s.connect("slow.y", "probe.u")
    s.run(0.04, 0.01, record=[])
    assert s["probe"].init_u == 7.0
    assert s["probe"].seen == [7.0] * 4


def test_gauss_seidel_with_linear_extrapolation_sees_the_slow_output_at_t_next():
    # rate 1 under Gauss-Seidel: a component stepped after the clock sees y(t_{n+1});
    # a linearly extrapolated slow clock stepped before it must give the same on a ramp
    h, m = 0.01, 4
    s = System()
    s.add("slow", Clock(), rate=m, extrapolation="linear")
    s.add("probe", Probe())
    s.connect("slow.y", "probe.u")
    r = s.run(0.4, h, record=["slow.y", "probe.u"], scheme="gauss-seidel")
    np.testing.assert_allclose(s["probe"].seen, (np.arange(40) + 1) * h, rtol=0, atol=1e-15)
    # recorded values are those at t_n (the lead applies only inside the step sweep)
    np.testing.assert_allclose(r["probe.u"][1:], r.time[1:], rtol=0, atol=1e-15)
    # stepped after the probe, the slow clock is seen at t_n (not yet stepped in this sweep)
    s = System()
    s.add("probe", Probe())
    s.add("slow", Clock(), rate=m, extrapolation="linear")
    s.connect("slow.y", "probe.u")
    s.run(0.4, h, record=[], scheme="gauss-seidel")
    np.testing.assert_allclose(s["probe"].seen, np.arange(40) * h, rtol=0, atol=1e-15)


@component
class Huge(Component):
    a: float = output_port(1e308, unit="m")
    b: float = output_port(1e308, unit="m")

    def do_step(self, t, h):
        pass


def test_large_finite_recorded_values_are_not_an_error():
    s = System()
    s.add("big", Huge())
    r = s.run(0.02, 0.01)
    assert r.status == "completed"
    np.testing.assert_array_equal(r["big.a"], [1e308] * 3)


@component
class Flags(Component):
    b: bool = output_port(False)
    i: int = output_port(0)

    def do_step(self, t, h):
        self.b = not self.b
        self.i += 3


def test_csv_writes_integer_and_boolean_series_as_integers(tmp_path):
    s = System()
    s.add("f", Flags())
    r = s.run(0.02, 0.01, record=["f.*"])
    lines = r.to_csv(tmp_path / "f.csv").read_text().splitlines()
    assert lines[0] == "time,f.b,f.i"
    assert lines[2:] == ["0.0,0,0", "0.01,1,3", "0.02,0,6"]
    big = Result(np.arange(2.0), {"n": np.array([2**60 + 1, -3], dtype=np.int64)})
    assert big.to_csv(tmp_path / "n.csv").read_text().splitlines()[2:] == ["0.0,1152921504606846977", "1.0,-3"]


def test_record_pattern_matching_only_parameters_is_reported():
    from cosim import WiringError

    s = System()
    s.add("f", Faulty())
    with pytest.raises(WiringError, match=r"'f.fail_at' matches no port that can be recorded.*metadata\['parameters'\]"):
        s.run(0.1, 0.1, record=["f.fail_at"])


def test_run_isolated_names_an_unknown_input():
    from cosim import WiringError

    with pytest.raises(WiringError, match=r"dut.uu: Probe has no input 'uu'; did you mean 'u'"):
        run_isolated(Probe(), inputs={"uu": 1.0}, step=0.1, stop_time=1.0)


@component
class Tracked(Component):
    y: float = output_port(0.0, unit="m")
    fail_setup: bool = parameter(False)
    terminated: int = 0

    def setup(self, start_time=0.0):
        super().setup(start_time)
        if self.fail_setup:
            raise RuntimeError("no licence")

    def do_step(self, t, h):
        pass

    def terminate(self):
        self.terminated += 1


def test_components_set_up_before_a_failure_are_terminated():
    s = System()
    ok = s.add("ok", Tracked())
    s.add("bad", Tracked(fail_setup=True))
    with pytest.raises(ComponentError, match="no licence"):
        s.run(0.1, 0.1)
    assert ok.terminated == 1
    s = System()
    ok = s.add("ok", Tracked())
    from cosim import WiringError

    with pytest.raises(WiringError, match="matches no port"):
        s.run(0.1, 0.1, record=["nothing.*"])  # fails after setup, before the loop
    assert ok.terminated == 1


def test_extrapolator_failure_at_start_keeps_the_result():
    @component
    class BadGet(Clock):
        def make_getter(self, names):
            get = super().make_getter(names)
            calls = [0]

            def g():
                calls[0] += 1
                if calls[0] == 5:  # 1 compile, 2-4 initialise propagation, 5 first update
                    raise RuntimeError("get failed")
                return get()

            return g

    s = System()
    s.add("slow", BadGet(), rate=2, extrapolation="linear")
    s.add("probe", Probe())
    s.connect("slow.y", "probe.u")
    with pytest.raises(ComponentError, match="get failed") as info:
        s.run(0.04, 0.01, record=["probe.u"])
    assert info.value.result is not None and info.value.result.status == "failed"


@component
class Unknown(Component):
    """No inputs; its output's dependencies are unknown (depends_on=None), refreshed by evaluate."""

    y: float = output_port(0.0, unit="s", depends_on=None)
    k: int = local_port(0)

    def evaluate(self):
        self.y = 0.01 * self.k

    def do_step(self, t, h):
        self.k += 1


def test_output_with_unknown_dependencies_is_evaluated_before_it_is_read():
    s = System()
    s.add("src", Unknown())
    s.add("probe", Probe())
    s.connect("src.y", "probe.u")
    s.run(0.04, 0.01, record=[])
    np.testing.assert_allclose(s["probe"].seen, [0.0, 0.01, 0.02, 0.03], rtol=0, atol=1e-15)


def test_scripted_inputs_are_evaluated_on_the_master_time_grid():
    seen = []

    def signal(t):
        seen.append(t)
        return t

    r = run_isolated(Probe(), inputs={"u": signal}, step=0.1, stop_time=0.1 + 1000 * 0.1, start_time=0.1,
                     record=["dut.u"])
    assert seen[:len(r.time)] == list(r.time)  # f(t0 + n*h), not f(t_{n-1} + h)
    np.testing.assert_array_equal(r["dut.u"], r.time)


# ---------------------------------------------------------------- direct transfers (plan.py)
@component
class Flip(Component):
    """State output y (3,) written into one of two buffers in turn (rebinding the attribute,
    as the contact component does): y_{n+1} = u_n + (1, 2, 3)."""

    u: np.ndarray = input_port(0.0, unit="m", shape=(3,))
    y: np.ndarray = output_port(0.0, unit="m", shape=(3,))

    def setup(self, start_time=0.0):
        super().setup(start_time)
        self._bufs = (np.zeros(3), np.zeros(3))
        self._k = 0

    def do_step(self, t, h):
        self._k ^= 1
        out = self._bufs[self._k]
        np.add(self.u, (1.0, 2.0, 3.0), out=out)
        self.y = out


@component
class Sum2(Component):
    """Feedthrough: y1 = u (depends on u only), y2 = u + w (times, s); counts its evaluations."""

    u: float = input_port(0.0, unit="s")
    w: float = input_port(0.0, unit="s")
    y1: float = output_port(0.0, unit="s", depends_on=("u",))
    y2: float = output_port(0.0, unit="s", depends_on=("u", "w"))
    calls: int = local_port(0)

    def evaluate(self):
        self.calls += 1
        self.y1 = self.u
        self.y2 = self.u + self.w

    def do_step(self, t, h):
        pass


def flip_ring():
    s = System("flips")
    s.add("a", Flip())
    s.add("b", Flip())
    s.connect("a.y", "b.u")
    s.connect("b.y", "a.u")
    return s


def test_direct_transfers_follow_rebound_outputs_and_never_alias_them(monkeypatch):
    import functools

    import cosim.master
    from cosim.plan import Direct, compile_plan

    runs = {}
    for direct in (True, False):
        monkeypatch.setattr(cosim.master, "compile_plan", functools.partial(compile_plan, direct=direct))
        s = flip_ring()
        runs[direct] = (s, s.run(0.01, 1e-3, record=["a.y", "b.u", "a.u"], progress=False))
    s, r = runs[True]
    # y of a after n steps: each pass through a component adds (1, 2, 3)
    np.testing.assert_array_equal(r["a.y"], np.arange(11)[:, None] * np.array([1.0, 2.0, 3.0]))
    for name in r:
        np.testing.assert_array_equal(r[name], runs[False][1][name])  # the generic path, bit for bit
    a, b = s["a"], s["b"]
    assert not np.shares_memory(b.u, a._bufs[0]) and not np.shares_memory(b.u, a._bufs[1])
    # the plan used the direct form for both connections
    for c in (a, b):
        c.setup(0.0)
    plan = compile_plan(s, cosim.plan.Clock())
    assert [type(op) for op in plan.propagate] == [Direct, Direct]


def test_a_component_is_evaluated_once_when_its_inputs_arrive_from_two_sources():
    s = System("two sources")
    s.add("A", Clock())
    s.add("C", Sum2())
    s.add("Z", Clock())
    s.add("p", Probe())
    s.connect("A.y", "C.u")
    s.connect("Z.y", "C.w")
    s.connect("C.y2", "p.u")
    s.run(0.005, 1e-3, record=[], progress=False)
    # y2 at t_n saw both clocks at t_n; one evaluation per propagation: the initial one,
    # one per component initialised, then one per point (6 points)
    np.testing.assert_allclose(s["p"].seen, 2e-3 * np.arange(5), rtol=0, atol=1e-15)
    assert s["C"].calls == 1 + 4 + 6


@component
class BadEvaluate(Double):
    def evaluate(self):
        if self.u > 0.0025:
            raise ValueError("negative stiffness")
        super().evaluate()


def test_a_failure_inside_the_compiled_propagation_names_its_component():
    s = System("blame")
    s.add("clock", Clock())
    s.add("dbl", BadEvaluate())
    s.add("p", Probe())
    s.connect("clock.y", "dbl.u")
    s.connect("dbl.y", "p.u")
    with pytest.raises(ComponentError, match=r"dbl.*t = 0\.003.*evaluate|dbl.*negative stiffness") as err:
        s.run(0.01, 1e-3, record=["clock.y"], progress=False)
    assert err.value.component == "dbl" and err.value.time == pytest.approx(0.003)
    assert "negative stiffness" in str(err.value)
    assert len(err.value.result.time) == 3
