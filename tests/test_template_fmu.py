"""The template component as an FMI 2 and FMI 3 FMU: validates, and reproduces the native run.

The exported FMU bundles ``cosim`` and ``components``; the template's numerics
(``structural``, with its TOML data file) come from the host here (the test runs from the
repository root).  A self-contained FMU also needs ``structural`` bundled by the exporter.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from components.template import Template
from cosim import export_fmu
from cosim.fmu import FMUComponent
from cosim.testing import run_isolated

STEP, STOP = 1e-5, 2e-3
EXPORTED = {"cutoff": 1500.0, "damping_zeta1": 0.01, "damping_zeta2": 0.02, "damping_f1": 5.0, "damping_f2": 300.0}
RECORD = ["dut.u_sleeve", "dut.rot_sleeve", "dut.v_sleeve", "dut.omega_sleeve", "dut.a_sleeve", "dut.alpha_sleeve",
          "dut.a_accel", "dut.E_kin", "dut.E_strain", "dut.W_sleeve", "dut.W_damp"]


def inputs() -> dict[str, object]:
    T = 5e-4
    s = lambda t: math.sin(math.pi * t / T) ** 2 if t < T else 0.0  # noqa: E731
    return {"F_sleeve": lambda t: np.array([4e5, -1e5, 2e5]) * s(t), "M_sleeve": lambda t: np.array([1e4, 3e4, 0.0]) * s(t)}


def run(component: object) -> dict[str, np.ndarray]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = run_isolated(component, step=STEP, stop_time=STOP, inputs=inputs(), record=RECORD, progress=False)
    return {n: np.asarray(r[n]) for n in RECORD}


def max_rel_diff(got: dict[str, np.ndarray], ref: dict[str, np.ndarray]) -> float:
    return max(float(np.max(np.abs(got[n] - r))) / (float(np.max(np.abs(r))) or 1.0) for n, r in ref.items())


@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    d = tmp_path_factory.mktemp("template_fmu")
    return {v: export_fmu(Template(**EXPORTED), d / f"template_fmi{v}.fmu", v) for v in (2, 3)}


@pytest.fixture(scope="module")
def native() -> dict[str, np.ndarray]:
    return run(Template(**EXPORTED))


@pytest.mark.parametrize("version", [2, 3])
def test_template_fmu_passes_fmpy_validation(fmus: dict[int, Path], version: int) -> None:
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmus[version])) == []


@pytest.mark.parametrize("version", [2, 3])
def test_template_fmu_ports(fmus: dict[int, Path], version: int) -> None:
    ports = FMUComponent(fmus[version]).ports
    ref = Template(**EXPORTED).ports
    assert set(ports) == set(ref)
    for name in ("F_sleeve", "u_sleeve", "a_accel"):
        assert ports[name].shape == ref[name].shape
    for name in ("u_sleeve", "rot_sleeve", "v_sleeve", "omega_sleeve"):
        assert ports[name].depends_on == () and ports[name].unit == ref[name].unit


@pytest.mark.parametrize("version", [2, 3])
def test_template_fmu_matches_native(fmus: dict[int, Path], native: dict[str, np.ndarray], version: int) -> None:
    assert np.abs(native["dut.u_sleeve"][-1] - native["dut.u_sleeve"][0]).max() > 1e-6  # it moved
    assert max_rel_diff(run(FMUComponent(fmus[version])), native) <= 1e-12
