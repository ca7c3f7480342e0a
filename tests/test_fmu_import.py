"""FMUComponent: importing FMI 2 co-simulation FMUs, here one written in C and compiled at test time."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest
from fmu_helpers import SPRING, STEP, STOP, build_c_fmu, max_rel_diff, oscillator, run

from components.oscillator import SpringDamper
from cosim import ComponentError, ParameterError
from cosim.fmu import FMUComponent
from cosim.ports import Causality, VarType


@pytest.fixture(scope="session")
def c_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_c_fmu(tmp_path_factory.mktemp("c_fmu"))


@pytest.fixture(scope="session")
def native() -> dict[str, np.ndarray]:
    return run(oscillator())


def test_c_fmu_passes_fmpy_validation(c_fmu: Path) -> None:
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(c_fmu)) == []


def test_ports_from_model_description(c_fmu: Path) -> None:
    ports = FMUComponent(c_fmu).ports
    native = SpringDamper().ports
    # the C model declares the same ports as the native one (plus warn_stretch and n_steps)
    for name, p in native.items():
        q = ports[name]
        assert (q.causality, q.type, q.unit, q.description) == (p.causality, p.type, p.unit, p.description), name
        if p.causality is Causality.OUTPUT:
            assert q.depends_on == p.depends_on, name
    # units of x_*/v_* come from the declaredType (TypeDefinitions), not the variable
    assert ports["x_a"].unit == "m" and ports["v_b"].unit == "m/s"
    assert ports["n_steps"].type is VarType.INTEGER and ports["n_steps"].depends_on == ()
    assert ports["c"].min == 0.0 and ports["k"].start == 1.0 and ports["warn_stretch"].start == 1e9


def test_c_spring_damper_reproduces_native_oscillator(c_fmu: Path, native: dict[str, np.ndarray]) -> None:
    spring = FMUComponent(c_fmu, SPRING)
    system = oscillator(spring=spring)
    result = system.run(STOP, STEP, record=["spring.*", "a.x", "a.v", "b.x", "b.v"], progress=False)
    got = {name: np.asarray(result[name]) for name in native}
    assert max_rel_diff(got, native) <= 1e-12
    # one fmi2DoStep per macro step: the FMU's discrete state output counts them
    assert result["spring.n_steps"][-1] == round(STOP / STEP)


def test_parameters_applied_before_initialisation(c_fmu: Path) -> None:
    comp = FMUComponent(c_fmu, {"k": 40.0})
    assert comp.parameters["k"] == 40.0 and comp.parameters["c"] == 0.0
    comp.set("c", 0.5)
    comp.setup(0.0)
    comp.make_setter(["x_a", "x_b", "v_a", "v_b"])([0.0, 0.25, 0.0, 2.0])
    get = comp.make_getter(["F_a", "n_steps", "E_spring", "F_b"])
    f_a, n_steps, energy, f_b = get()
    assert f_a == 40.0 * 0.25 + 0.5 * 2.0 and f_b == -f_a
    assert energy == 0.5 * 40.0 * 0.25**2
    assert n_steps == 0 and isinstance(n_steps, int)
    assert comp.get("k") == 40.0
    comp.initialise()
    comp.do_step(0.0, 0.1)
    assert comp.get("n_steps") == 1
    comp.terminate()


def test_unknown_parameter_names_fmu_and_close_matches(c_fmu: Path) -> None:
    with pytest.raises(ParameterError) as info:
        FMUComponent(c_fmu, {"kk": 1.0})
    msg = str(info.value)
    assert "CSpringDamper.fmu" in msg and "'kk'" in msg and "'k'" in msg
    with pytest.raises(ParameterError, match=r"'x_a' is an input, not a parameter"):
        FMUComponent(c_fmu, {"x_a": 1.0})


def test_parameter_outside_declared_range(c_fmu: Path) -> None:
    with pytest.raises(ParameterError) as info:
        FMUComponent(c_fmu, {"c": -1.0})
    msg = str(info.value)
    assert "'c' = -1.0" in msg and "[0, inf]" in msg and "CSpringDamper.fmu" in msg


def test_fmu_error_carries_its_log_and_the_function(c_fmu: Path) -> None:
    comp = FMUComponent(c_fmu, {"k": -2.0})
    comp.instance_name = "spring"
    with pytest.raises(ComponentError) as info:
        comp.setup(0.0)
    err = info.value
    assert err.component == "spring"
    assert "fmi2EnterInitializationMode" in err.message and "Error" in err.message
    assert any("stiffness k = -2 N/m is invalid" in line for line in err.log)


def test_do_step_error_is_component_error(c_fmu: Path) -> None:
    comp = FMUComponent(c_fmu)
    comp.setup(0.0)
    comp.initialise()
    with pytest.raises(ComponentError) as info:
        comp.do_step(0.5, -0.1)
    assert "fmi2DoStep failed with status Error" in info.value.message
    assert any("step size h = -0.1 s is invalid" in line for line in info.value.log)
    comp.terminate()


def test_fmu_warning_becomes_logging_warning(c_fmu: Path, caplog: pytest.LogCaptureFixture) -> None:
    spring = FMUComponent(c_fmu, {**SPRING, "warn_stretch": 0.05})
    with caplog.at_level(logging.WARNING, logger="cosim.fmu"):
        result = oscillator(spring=spring).run(STOP, STEP, record=["b.x"], progress=False)
    assert result.metadata["status"] == "completed"
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert any("fmi2DoStep returned Warning" in w for w in warnings)
    assert any("above warn_stretch = 0.05 m" in w for w in warnings)


def test_state_not_supported_names_fmu(c_fmu: Path) -> None:
    comp = FMUComponent(c_fmu)
    comp.setup(0.0)
    with pytest.raises(NotImplementedError, match=r"CSpringDamper\.fmu.*canGetAndSetFMUstate"):
        comp.get_state()
    comp.terminate()


def test_unknown_port_and_setting_an_output(c_fmu: Path) -> None:
    comp = FMUComponent(c_fmu)
    comp.setup(0.0)
    with pytest.raises(KeyError, match=r"no port 'F_c'.*F_a"):
        comp.make_getter(["F_c"])
    with pytest.raises(KeyError, match=r"'F_a' is an output"):
        comp.set("F_a", 1.0)
    comp.terminate()


def test_same_fmu_component_runs_twice(c_fmu: Path, native: dict[str, np.ndarray]) -> None:
    # terminate frees the instance; a second run instantiates afresh from the start values
    system = oscillator(spring=FMUComponent(c_fmu, SPRING))
    first = run(system)
    second = run(system)
    assert max_rel_diff(first, native) <= 1e-12 and max_rel_diff(second, native) <= 1e-12


def test_discard_is_component_error_through_the_master(c_fmu: Path) -> None:
    spring = FMUComponent(c_fmu, {**SPRING, "discard_stretch": 0.09})
    with pytest.raises(ComponentError) as info:
        oscillator(spring=spring).run(STOP, STEP, record=["b.x"], progress=False)
    err = info.value
    assert err.component == "spring" and err.time is not None
    assert "fmi2DoStep failed with status Discard" in str(err)
    assert any("above discard_stretch = 0.09 m" in line for line in err.log)
    # the run up to the failure is kept: b starts at x = 0.1 > 0.09, so the very first step fails
    assert err.result is not None and err.result.metadata["status"] == "failed"


def test_setup_error_through_the_master_names_fmu_function_and_cause(c_fmu: Path) -> None:
    with pytest.raises(ComponentError) as info:
        oscillator(spring=FMUComponent(c_fmu, {"k": -2.0})).run(STOP, STEP, progress=False)
    text = str(info.value)
    assert "'spring'" in text and "CSpringDamper.fmu" in text and "fmi2EnterInitializationMode" in text
    assert "stiffness k = -2 N/m is invalid" in text
