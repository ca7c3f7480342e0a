"""The pile + soil component as an FMI 2 and FMI 3 FMU (issue 4, verification item 7).

Array port sizes (sleeve nodes, field outputs) are fixed in the modelDescription at export:
parameters that change them (penetration, dz, lengths, sleeve geometry) must be set when
exporting, not on the FMU.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from components.pile import Pile
from cosim import export_fmu
from cosim.fmu import FMUComponent
from cosim.testing import run_isolated

T = 2e-3
STEP, STOP = 5e-5, 0.01
EXPORTED = {"inclination": 1.0, "azimuth": 20.0, "hammer_mass": 5000.0, "hammer_inertia": 8000.0, "hammer_cog_height": 3.0}
RECORD = ["dut.w_head", "dut.v_head", "dut.u_head_x", "dut.u_sleeve_x", "dut.u_sleeve_y", "dut.du_sleeve_x",
          "dut.N_head", "dut.N_gauge", "dut.E_kin_axial", "dut.E_strain_lateral", "dut.W_F_head", "dut.W_sleeve",
          "dut.w_field", "dut.u_field_y"]


def _pulse(a: float, delay: float = 0.0):
    return lambda t: a * math.sin(math.pi * (t - delay) / T) ** 2 if delay <= t < delay + T else 0.0


def inputs() -> dict[str, object]:
    q = _pulse(1e4, 1e-3)
    return {"F_head": _pulse(1e6), "Q_head_x": _pulse(3e4), "Q_head_y": _pulse(-1e4), "q_sleeve_y": lambda t: np.full(4, q(t))}


def run(component: object) -> dict[str, np.ndarray]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = run_isolated(component, step=STEP, stop_time=STOP, inputs=inputs(), record=RECORD, progress=False)
    return {n: np.asarray(r[n]) for n in RECORD}


def max_rel_diff(got: dict[str, np.ndarray], ref: dict[str, np.ndarray]) -> float:
    return max(float(np.max(np.abs(got[n] - r))) / (float(np.max(np.abs(r))) or 1.0) for n, r in ref.items())


@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    d = tmp_path_factory.mktemp("pile_fmu")
    return {v: export_fmu(Pile(**EXPORTED), d / f"pile_fmi{v}.fmu", v) for v in (2, 3)}


@pytest.mark.parametrize("version", [2, 3])
def test_pile_fmu_passes_fmpy_validation(fmus: dict[int, Path], version: int) -> None:
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmus[version])) == []


@pytest.mark.parametrize("version", [2, 3])
def test_pile_fmu_ports(fmus: dict[int, Path], version: int) -> None:
    ports = FMUComponent(fmus[version]).ports
    native = Pile(**EXPORTED).ports
    assert set(ports) == set(native)
    for name in ("q_sleeve_x", "u_sleeve_x", "z_sleeve", "w_field"):
        assert ports[name].shape == native[name].shape
    for name in ("w_head", "v_head", "u_sleeve_x", "du_sleeve_y"):
        assert ports[name].depends_on == ()
        assert ports[name].unit == native[name].unit


@pytest.mark.parametrize("version", [2, 3])
def test_pile_fmu_matches_native(fmus: dict[int, Path], version: int) -> None:
    assert max_rel_diff(run(FMUComponent(fmus[version])), run(Pile(**EXPORTED))) <= 1e-12


@pytest.mark.parametrize("version", [2, 3])
def test_pile_fmu_with_parameters_set_on_the_fmu(fmus: dict[int, Path], version: int) -> None:
    changed = {"soil_frequency": 30.0, "C_a": 0.8, "shaft_damping": False}
    got = run(FMUComponent(fmus[version], changed))
    ref = run(Pile(**EXPORTED, **changed))
    assert max_rel_diff(got, ref) <= 1e-12
    assert max_rel_diff(got, run(Pile(**EXPORTED))) > 1e-3  # the parameters took effect
