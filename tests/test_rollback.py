"""Step rejection: a component that refuses steps above h_max (native, and the C FMU
"Picky" for FMI 2 and 3) is stepped through by restoring every component and retaking
the step in halves, then returning to the nominal grid."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim import FMUComponent, ParameterError
from cosim.algorithm import GaussSeidel, Jacobi, Rollback
from cosim.errors import ComponentError, StepRejected
from fmu_helpers import build_stair_fmu
from fmu_picky import EstimatingLag, Lag, build_picky_fmu, lag_system

H, STOP = 0.1, 1.0  # h_max = 0.03: every macro step needs two halvings (0.1 -> 0.05 -> 0.025)


@pytest.fixture(scope="module")
def picky(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    d = tmp_path_factory.mktemp("picky")
    return {v: build_picky_fmu(d, v) for v in (2, 3)}


def _x(result) -> np.ndarray:
    return np.asarray(result["lag.x"])


def test_reference_is_the_lag_at_a_quarter_step() -> None:
    # the closed form of forward Euler for x' = t - x, x(0) = 1, at step k: independent check
    # of the reference the rollback runs are compared with
    k = H / 4
    ref = _x(lag_system(Lag()).run(STOP, k, record=["lag.x"], progress=False))
    n = np.arange(ref.size)
    # x_n = (t_n - 1) + 2 (1 - k)^n  solves x_{n+1} = x_n + k (t_n - x_n) with x_0 = 1
    assert np.max(np.abs(ref - ((n * k - 1) + 2 * (1 - k) ** n))) < 1e-14


def test_discard_without_rollback_is_fatal() -> None:
    with pytest.raises(StepRejected) as info:
        lag_system(Lag()).run(STOP, H, record=["lag.x"], progress=False)
    assert info.value.component == "lag" and "above h_max" in str(info.value)
    assert isinstance(info.value, ComponentError)


@pytest.mark.parametrize("scheme", [Jacobi, GaussSeidel])
def test_native_rejection_halves_until_accepted(scheme: type) -> None:
    lag = Lag()
    result = lag_system(lag).run(STOP, H, record=["lag.x"], progress=False, scheme=scheme(rollback=True))
    ref = _x(lag_system(Lag()).run(STOP, H / 4, record=["lag.x"], progress=False, scheme=scheme()))
    assert np.allclose(result.time, np.arange(11) * H, rtol=0, atol=1e-15)  # the nominal grid
    assert np.max(np.abs(_x(result) - ref[::4])) <= 1e-15
    # per macro step n: h refused, h/2 refused, h/4 x 4 accepted (then h/2 refused again)
    calls = lag.calls
    assert len(calls) == 10 * 7
    for n in range(10):
        block = calls[7 * n: 7 * n + 7]
        t, q = n * H, H / 4
        assert block == [(t, H), (t, H / 2), (t, q), (t + q, q), (t + 2 * q, H / 2), (t + 2 * q, q), (t + 3 * q, q)]
    control = result.metadata["step_control"]
    assert control["rejected_steps"] == 30 and control["substeps"] == 40
    assert control["first_rejection"] == {"t": 0.0, "h": H, "component": "lag"}


def test_error_estimate_hook_rejects_like_a_discard() -> None:
    est = EstimatingLag()
    result = lag_system(est).run(STOP, H, record=["lag.x"], progress=False, scheme=Jacobi(rollback=True))
    ref = _x(lag_system(Lag()).run(STOP, H / 4, record=["lag.x"], progress=False))
    assert np.max(np.abs(_x(result) - ref[::4])) <= 1e-15
    assert result.metadata["step_control"]["rejected_steps"] == 30
    # without step rejection the estimate is not asked for: the plain run at h
    plain = lag_system(EstimatingLag()).run(STOP, H, record=["lag.x"], progress=False)
    assert abs(_x(plain)[-1] - _x(result)[-1]) > 1e-3


def test_too_many_halvings_is_a_clear_error() -> None:
    with pytest.raises(StepRejected) as info:
        lag_system(Lag(h_max=1e-3)).run(STOP, H, record=["lag.x"], progress=False,
                                         scheme=Jacobi(rollback=Rollback(max_halvings=3)))
    assert "still rejected after 3 halvings" in str(info.value) and info.value.component == "lag"
    assert info.value.result.metadata["status"] == "failed"


@pytest.mark.parametrize("version", [2, 3])
def test_fmu_discard_is_stepped_through(picky: dict, version: int) -> None:
    native = _x(lag_system(Lag()).run(STOP, H, record=["lag.x"], progress=False, scheme=Jacobi(rollback=True)))
    fmu = FMUComponent(picky[version])
    result = lag_system(fmu).run(STOP, H, record=["lag.x"], progress=False, scheme=Jacobi(rollback=True))
    assert np.max(np.abs(_x(result) - native)) <= 1e-15
    assert result.metadata["step_control"]["rejected_steps"] == 30
    with pytest.raises(StepRejected) as info:
        lag_system(FMUComponent(picky[version])).run(STOP, H, record=["lag.x"], progress=False)
    assert info.value.component == "lag" and "Discard" in str(info.value)
    assert any("above h_max" in line for line in info.value.log)


def test_components_without_state_access_are_refused_by_name(tmp_path: Path) -> None:
    from cosim import System

    stair = build_stair_fmu(tmp_path, 2)  # canGetAndSetFMUstate is false
    system = System("refuse")
    system.add("stair", FMUComponent(stair))
    system.add("lag", Lag())
    system.leave_free("lag.u", reason="only the refusal is tested")
    with pytest.raises(ParameterError) as info:
        system.run(1.0, 0.5, progress=False, scheme=Jacobi(rollback=True))
    msg = str(info.value)
    assert "stair (FMU stair_fmi2.fmu: canGetAndSetFMUstate is false)" in msg and "lag" not in msg.split("state:")[1]


def test_options_are_validated() -> None:
    with pytest.raises(ParameterError, match="max_halvings"):
        Rollback(max_halvings=0)
    with pytest.raises(ParameterError, match="rollback"):
        Jacobi(rollback="yes")  # type: ignore[arg-type]
