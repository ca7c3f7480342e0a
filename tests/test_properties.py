"""Property-based tests (hypothesis): every input ends in a valid run or in one of the
project's own errors naming its cause; none is accepted silently outside its declared range.

Categories: parameters of every shipped component (discovered from ``components/``, so a
new component is covered without editing this file), set-up + a two-step run of the
components that set up quickly, run arguments, wiring, and the ``cosim`` command line.
Seeded (``derandomize``) and bounded (``max_examples``); every example runs under an alarm
so a hang fails the test instead of stalling the suite.  ``OUTCOMES`` counts the cases per
category and outcome; the last test prints it (``pytest -s``).
"""

from __future__ import annotations

import collections
import contextlib
import importlib
import inspect
import math
import pkgutil
import signal
import warnings
from typing import Any

import attrs
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import components
from cosim.component import Component
from cosim.errors import CosimError, ParameterError
from cosim.ports import BOOL_WORDS, PORT_KEY, Causality, VarType, declared_range
from cosim.system import System

TWO_MASS = "scenarios.two_mass:SCENARIO"
OUTCOMES: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
SETTINGS = dict(derandomize=True, database=None, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
#: set-up of these takes seconds (modal reduction): their parameters are checked at construction only
SLOW_SETUP = {"Template"}


class Hang(Exception):
    pass


@contextlib.contextmanager
def alarm(seconds: int = 30):
    def fire(signum, frame):
        raise Hang(f"no answer within {seconds} s")

    previous = signal.signal(signal.SIGALRM, fire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def shipped_components() -> list[type]:
    found = []
    for info in pkgutil.iter_modules(components.__path__):
        mod = importlib.import_module(f"components.{info.name}")
        for obj in vars(mod).values():
            if (inspect.isclass(obj) and issubclass(obj, Component) and obj.__module__ == mod.__name__
                    and attrs.has(obj)):
                found.append(obj)
    return sorted(found, key=lambda c: c.__name__)


def parameter_fields(cls: type) -> list[attrs.Attribute]:
    return [f for f in attrs.fields(cls) if (m := f.metadata.get(PORT_KEY)) and m.causality is Causality.PARAMETER]


CASES = [(cls, f) for cls in shipped_components() for f in parameter_fields(cls)]
JUNK = [None, "", "abc", "nan", "inf", "1e400", "true", "No", "maybe", True, False, 0, 1, -1, 2, [], [1.0],
        [1.0, 2.0], [[1.0]], {}, object(), float("nan"), float("inf"), -float("inf"), 1e300, -1e300, 1e-300]


def value_strategy(field: attrs.Attribute) -> st.SearchStrategy:
    rng = declared_range(field)
    numbers = st.floats(allow_nan=True, allow_infinity=True) | st.integers(-10**9, 10**9)
    choices = [st.sampled_from(JUNK), numbers, numbers.map(str), st.text(max_size=6)]
    if rng is not None:
        lo, hi = max(rng.low, -1e6), min(rng.high, 1e6)
        if lo < hi:
            inside = st.floats(lo, hi, exclude_min=rng.low_open, exclude_max=rng.high_open)
            choices += [inside, inside.map(repr)]
    shape = field.metadata[PORT_KEY].shape
    if not callable(shape) and shape:
        choices.append(st.lists(st.floats(0, 50), min_size=0, max_size=5))
    return st.one_of(choices)


def field_type(field: attrs.Attribute) -> VarType:
    return field.metadata[PORT_KEY].type


def meaning(value: Any, vtype: VarType) -> Any:
    """What a value accepted for ``vtype`` must have been stored as (None: no rule to check)."""
    if vtype is VarType.BOOLEAN:
        if isinstance(value, str):
            return BOOL_WORDS.get(value.strip().lower(), "REJECT")
        if isinstance(value, bool) or value in (0, 1) and not isinstance(value, float):
            return bool(value)
        return "REJECT"
    if vtype is VarType.REAL and (isinstance(value, bool) or value is None):
        return "REJECT"
    return None


@pytest.mark.parametrize("cls,field", CASES, ids=[f"{c.__name__}.{f.name}" for c, f in CASES])
@settings(max_examples=12, **SETTINGS)
@given(data=st.data())
def test_every_parameter_value_is_stored_as_declared_or_refused_naming_it(cls, field, data):
    value = data.draw(value_strategy(field))
    meta = field.metadata[PORT_KEY]
    with alarm(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            comp = cls(**{field.name: value})
        except CosimError as exc:
            assert field.name in str(exc), (value, str(exc))
            OUTCOMES["parameters"]["refused (ParameterError naming it)"] += 1
            return
    stored = getattr(comp, field.name)
    rule = meaning(value, meta.type)
    assert rule != "REJECT", f"{cls.__name__}.{field.name} accepted {value!r} as {stored!r}"
    if rule is not None:
        assert stored is rule
    shape = meta.shape(comp) if callable(meta.shape) else meta.shape
    if shape:
        assert isinstance(stored, np.ndarray) and stored.shape == tuple(shape)
    else:
        assert isinstance(stored, meta.type.python_type), (value, stored)
    rng = declared_range(field)
    if rng is not None:
        assert rng.contains(stored), f"{cls.__name__}.{field.name} = {stored!r} outside {rng.valid}"
    if meta.type is VarType.REAL and not shape and isinstance(value, str):
        assert stored == float(value)
    # the same rule through set() (as cosim run --param uses)
    other = cls()
    try:
        other.set(field.name, value)
    except CosimError:
        raise AssertionError(f"{cls.__name__}: constructor took {value!r}, set() refused it")
    OUTCOMES["parameters"]["accepted as declared"] += 1


def plausible_strategy(field: attrs.Attribute) -> st.SearchStrategy:
    """Values a user would try: within the declared range, or the default scaled by 0.5-2."""
    meta = field.metadata[PORT_KEY]
    default = field.default
    if meta.type is VarType.BOOLEAN:
        return st.sampled_from([True, False, "yes", "no", "0", "1"])
    if meta.type is VarType.INTEGER:
        return st.integers(0, 4)
    if meta.type is VarType.STRING or isinstance(default, attrs.Factory):
        return st.nothing()  # not drawn: the caller leaves these at their defaults
    scaled = st.floats(0.5, 2.0).map(lambda f: float(default) * f)
    rng = declared_range(field)
    if rng is not None and rng.low > -1e6 and rng.high < 1e6:
        return scaled | st.floats(rng.low, rng.high, exclude_min=rng.low_open, exclude_max=rng.high_open)
    return scaled


QUICK = [c for c in shipped_components() if c.__name__ not in SLOW_SETUP]


@pytest.mark.parametrize("cls", QUICK, ids=[c.__name__ for c in QUICK])
@settings(max_examples=10, **SETTINGS)
@given(data=st.data())
def test_components_with_random_valid_parameters_run_or_fail_by_name(cls, data):
    fields = [f for f in parameter_fields(cls) if not isinstance(f.default, attrs.Factory)
              and field_type(f) is not VarType.STRING]
    chosen = data.draw(st.lists(st.sampled_from(fields), min_size=1, max_size=3, unique_by=lambda f: f.name))
    params = {f.name: data.draw(plausible_strategy(f)) for f in chosen}
    system = System("one")
    with alarm(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            system.add("c", cls(**params))
            r = system.run(2e-6, 1e-6, progress=False)
        except CosimError as exc:
            assert str(exc).strip()
            OUTCOMES["component set-up and run"][type(exc).__name__] += 1
            return
    assert r.status == "completed" and len(r.time) == 3
    OUTCOMES["component set-up and run"]["completed"] += 1


SPECIAL = [float("nan"), float("inf"), -float("inf"), 0.0, -1.0, 1e300, 1e-300, None, "abc", "0.01", True, [0.01]]


def mostly(valid: st.SearchStrategy, bad: st.SearchStrategy) -> st.SearchStrategy:
    """``valid`` about 7 times in 10, else ``bad`` (so whole runs with every argument valid occur)."""
    return st.integers(0, 9).flatmap(lambda i: valid if i < 7 else bad)


@settings(max_examples=60, **SETTINGS)
@given(stop=mostly(st.sampled_from([0.01, 0.02, 0.005]), st.sampled_from(SPECIAL) | st.floats(0, 0.05)),
       step=mostly(st.sampled_from([1e-3, 5e-4, 0.0025]), st.sampled_from(SPECIAL) | st.floats(1e-4, 1e-2)),
       start=mostly(st.just(0.0), st.sampled_from([-0.01, float("nan"), "x", None])),
       record=mostly(st.sampled_from([None, "a.*", ["a.x", "b.*"]]), st.sampled_from([[None], [""], 5, ["nope.*"]])),
       every=mostly(st.sampled_from([1, 2]), st.sampled_from([0, -1, True, 1.5, "2"])),
       scheme=mostly(st.sampled_from(["jacobi", "gauss-seidel"]), st.sampled_from(["nope", 3])))
def test_run_arguments_give_a_run_or_a_named_error(stop, step, start, record, every, scheme):
    from scenarios.two_mass import build

    with alarm(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            r = build().run(stop, step, start_time=start, record=record, record_every=every, scheme=scheme,
                            progress=False)
        except CosimError as exc:
            assert str(exc).strip()
            OUTCOMES["run arguments"][type(exc).__name__] += 1
            return
    # accepted: then every argument was one a run can mean
    h, t1, t0 = float(step), float(stop), float(start)
    assert math.isfinite(h) and h > 0 and math.isfinite(t1) and t1 > t0
    assert isinstance(every, int) and not isinstance(every, bool) and every >= 1
    n = round((t1 - t0) / h)
    assert r.status == "completed" and len(r.time) == n // every + 1
    assert abs(r.time[-1] - (t0 + (n // every) * every * h)) <= 1e-9 * abs(t1) + 1e-12
    OUTCOMES["run arguments"]["completed"] += 1


PORTS = ["a.x", "a.v", "a.F", "b.x", "b.v", "b.F", "spring.x_a", "spring.v_a", "spring.x_b", "spring.v_b",
         "spring.F_a", "spring.F_b", "spring.E_spring", "a.nope", "c.x", "a", ".x", "a.x.y", "", "spring.k"]


RIGHT = [("a.x", "spring.x_a"), ("a.v", "spring.v_a"), ("spring.F_a", "a.F"), ("b.x", "spring.x_b"),
         ("b.v", "spring.v_b"), ("spring.F_b", "b.F")]


@settings(max_examples=60, **SETTINGS)
@given(pairs=mostly(st.just(RIGHT), st.lists(st.sampled_from(RIGHT), max_size=6)).flatmap(
           lambda right: st.lists(st.tuples(st.sampled_from(PORTS), st.sampled_from(PORTS)), max_size=2).map(
               lambda extra: right + extra) | st.just(right)),
       leave=mostly(st.just([]), st.lists(st.sampled_from(PORTS), max_size=2)))
def test_random_wiring_runs_or_lists_its_problems(pairs, leave):
    from components.oscillator import Mass, SpringDamper

    system = System("wired")
    system.add("a", Mass(m=1.0, x0=0.1))
    system.add("spring", SpringDamper(k=100.0))
    system.add("b", Mass(m=2.0))
    with alarm(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            for src, dst in pairs:
                system.connect(src, dst)
            if leave:
                system.leave_free(*leave, reason="property test")
            r = system.run(0.005, 1e-3, progress=False)
        except CosimError as exc:
            assert str(exc).strip()
            OUTCOMES["wiring"][type(exc).__name__] += 1
            return
    assert r.status == "completed"
    OUTCOMES["wiring"]["completed"] += 1


CLI_NUMBERS = ["0.01", "0.005", "0.01", "0.02", "0", "-1", "nan", "inf", "1e300", "1e-300", "abc", "", "0.001", "0.002"]
CLI_PARAMS = ["a.m=2", "a.m=abc", "a.m=-1", "a.m=nan", "spring.k=1e3", "spring.c=true", "monolithic=no",
              "monolithic=yes", "monolithic=maybe", "k=200", "nope=1", "a.nope=1", "a.m", "=1", "b.m='3'",
              "x_a0=0.2", "spring.k=[1,2]"]


@settings(max_examples=40, **SETTINGS)
@given(stop=mostly(st.sampled_from(["0.01", "0.02"]), st.sampled_from(CLI_NUMBERS)),
       step=mostly(st.sampled_from([None, "0.001"]), st.sampled_from(CLI_NUMBERS)),
       params=mostly(st.lists(st.sampled_from(["a.m=2", "spring.k=1e3", "monolithic=no", "x_a0=0.2"]), max_size=2),
                     st.lists(st.sampled_from(CLI_PARAMS), max_size=3)),
       out=mostly(st.sampled_from(["r.h5", "r.npz", "r.csv", "sub/dir/"]),
                  st.sampled_from(["r.txt", "afile/r.npz", "afile"])),
       extra=mostly(st.sampled_from([[], ["--record", "a.*"], ["--record-every", "2"]]),
                    st.sampled_from([["--record", "zz.*"], ["--record-every", "0"]])))
def test_cli_run_arguments_end_in_an_exit_code_and_one_line(tmp_path_factory, capsys, stop, step, params, out,
                                                             extra):
    from cosim.cli import main

    d = tmp_path_factory.mktemp("cli")
    (d / "afile").write_text("a file, not a directory")
    argv = ["run", TWO_MASS, "--stop", stop, "-o", str(d / out), "--no-plot", "--no-progress", *extra]
    if step is not None:
        argv += ["--step", step]
    for p in params:
        argv += ["-p", p]
    message = ""
    with alarm(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse (a number that is not one) or the CLI's own one-line exits
            code = exc.code if isinstance(exc.code, int) else 2
            message = "" if isinstance(exc.code, int) else str(exc.code)  # what Python prints on exit
    err = capsys.readouterr().err + message
    assert "Traceback" not in err
    assert code in (0, 2, 130), (argv, code, err)
    if code:
        assert err.strip(), argv
    OUTCOMES["command line"][f"exit {code}"] += 1


def test_zz_print_the_case_counts():
    total = 0
    for category, counts in OUTCOMES.items():
        n = sum(counts.values())
        total += n
        print(f"\n{category}: {n} cases: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    if total == 0:
        pytest.skip("counts only the cases the other tests of this module ran")
    print(f"\nall categories: {total} cases")
