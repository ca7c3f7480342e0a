"""State save and restore is exact: after ``set_state`` a component retakes the same steps
to the last bit, for native components (the default deep copy and the components' own
get_state) and for FMUs (fmi2GetFMUstate / fmi3GetFMUState, the C fixture and exported
pythonfmu FMUs), including a state refreshed in place with ``update_state``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from components.hammer import Hammer
from components.oscillator import Mass, TwoMassOscillator
from components.pile import Pile
from cosim import Component, FMUComponent, export_fmu
from cosim.ports import Causality, VarType
from fmu_picky import Lag, build_picky_fmu


def _outputs(comp: Component) -> np.ndarray:
    names = [n for n, p in comp.ports.items() if p.causality is Causality.OUTPUT and p.type is VarType.REAL]
    return np.concatenate([np.ravel(np.asarray(comp.get(n), float)) for n in names])


def _steps(comp: Component, t0: float, h: float, n: int, inputs: dict[str, Any]) -> np.ndarray:
    rows = []
    for i in range(n):
        for name, value in inputs.items():
            comp.set(name, value(t0 + i * h) if callable(value) else value)
        comp.evaluate()
        comp.do_step(t0 + i * h, h)
        rows.append(_outputs(comp))
    return np.array(rows)


def check_restore(comp: Component, h: float, inputs: dict[str, Any], n: int = 6) -> float:
    """Worst |difference| / max|value| between a retaken stretch and the first take."""
    comp.setup(0.0)
    try:
        for name, value in inputs.items():
            comp.set(name, value(0.0) if callable(value) else value)
        comp.initialise()
        _steps(comp, 0.0, h, n, inputs)
        saved_outputs = _outputs(comp)
        state = comp.get_state()
        first = _steps(comp, n * h, h, n, inputs)
        comp.set_state(state)
        assert np.array_equal(_outputs(comp), saved_outputs)
        again = _steps(comp, n * h, h, n, inputs)
        # refreshed in place: saved at the end of the second take, restored after a third
        later_outputs = _outputs(comp)
        state = comp.update_state(state)
        third = _steps(comp, 2 * n * h, h, n, inputs)
        comp.set_state(state)
        assert np.array_equal(_outputs(comp), later_outputs)
        fourth = _steps(comp, 2 * n * h, h, n, inputs)
    finally:
        comp.terminate()
    scale = max(float(np.max(np.abs(first))), 1e-300)
    return max(float(np.max(np.abs(again - first))), float(np.max(np.abs(fourth - third)))) / scale


NATIVE = {
    "mass (default deep copy)": (lambda: Mass(m=2.0, x0=0.1, v0=-0.3), 0.01, {"F": lambda t: np.sin(7 * t)}),
    "oscillator": (lambda: TwoMassOscillator(k=40.0, c=0.7, x_b0=0.1), 0.01, {}),
    "lag": (lambda: Lag(), 0.01, {"u": lambda t: t}),
    "pile": (lambda: Pile(), 5e-5, {"F_head": lambda t: 2e6 * t / 3e-4, "Q_head_x": 1e4}),
    "hammer": (lambda: Hammer(), 1e-5, {"w_head": lambda t: 1e-4 * t / 3e-4}),
}


@pytest.mark.parametrize("kind", list(NATIVE))
def test_native_state_restore_is_exact(kind: str) -> None:
    make, h, inputs = NATIVE[kind]
    assert check_restore(make(), h, inputs) <= 1e-15


@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, int], Path]:
    d = tmp_path_factory.mktemp("state_fmus")
    out = {}
    for v in (2, 3):
        out["picky", v] = build_picky_fmu(d, v)
        out["mass", v] = export_fmu(Mass(m=2.0, x0=0.1, v0=-0.3), d / f"mass_fmi{v}.fmu", v)
    return out


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("kind", ["picky", "mass"])
def test_fmu_state_restore_is_exact(fmus: dict, kind: str, version: int) -> None:
    comp = FMUComponent(fmus[kind, version])
    assert comp.can_get_state
    inputs = {"u": lambda t: t} if kind == "picky" else {"F": lambda t: np.sin(7 * t)}
    assert check_restore(comp, 0.01, inputs) <= 1e-15


def test_fmu_reproduces_its_native_twin_through_a_restore(fmus: dict) -> None:
    # the C fixture and its Python twin round alike (no FMA): restoring changes nothing
    native = Lag()
    fmu = FMUComponent(fmus["picky", 2])
    rows = []
    for comp in (native, fmu):
        comp.setup(0.0)
        comp.initialise()
        _steps(comp, 0.0, 0.01, 4, {"u": lambda t: t})
        s = comp.get_state()
        _steps(comp, 0.04, 0.01, 4, {"u": 5.0})
        comp.set_state(s)
        rows.append(_steps(comp, 0.04, 0.01, 4, {"u": lambda t: t}))
        comp.terminate()
    assert np.array_equal(rows[0], rows[1])
