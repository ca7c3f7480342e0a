"""The hammer as an FMI 2 and FMI 3 FMU (issue 3): fmpy validation and test 3 reproduced.

The FMU wraps the same native component (cosim.export), so swapped for the native hammer in
the rigid-ram-on-dashpot verification (tests/test_hammer.py, item 3) it must give the same
numbers to round-off.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from components.hammer import Hammer
from components.testing_parts import DashpotPile
from cosim import export_fmu
from cosim.fmu import FMUComponent
from cosim.system import System

from test_hammer import RIGID_CASE, RIGID_H, Z_PILE, refined_peak, rigid_closed_form

STOP = 4e-3
RECORD = ["hammer.F_head", "hammer.Q_head_x", "hammer.w_anvil", "hammer.v_ram", "hammer.E_kin",
          "hammer.E_strain", "hammer.W_follower", "hammer.contact_ram_anvil", "hammer.first_blow"]


def run(hammer: object) -> dict[str, np.ndarray]:
    s = System("rigid_ram_on_dashpot")
    s.add("pile", DashpotPile(Z=Z_PILE))
    s.add("hammer", hammer)
    s.connect("hammer.F_head", "pile.F_head")
    s.connect("pile.w_head", "hammer.w_head")
    s.connect("pile.v_head", "hammer.v_head")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = s.run(round(STOP / RIGID_H) * RIGID_H, RIGID_H, record=RECORD, progress=False)
    out = {n: np.asarray(r[n], dtype=float) for n in RECORD}
    out["time"] = r.time
    return out


@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    d = tmp_path_factory.mktemp("hammer_fmu")
    return {v: export_fmu(Hammer(**RIGID_CASE), d / f"hammer_fmi{v}.fmu", v) for v in (2, 3)}


@pytest.fixture(scope="module")
def native() -> dict[str, np.ndarray]:
    return run(Hammer(**RIGID_CASE))


@pytest.mark.parametrize("version", [2, 3])
def test_hammer_fmu_passes_fmpy_validation(fmus: dict[int, Path], version: int) -> None:
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmus[version])) == []


@pytest.mark.parametrize("version", [2, 3])
def test_hammer_fmu_ports_match_native(fmus: dict[int, Path], version: int) -> None:
    ports = FMUComponent(fmus[version]).ports
    ref = Hammer().ports
    assert set(ports) == set(ref)
    assert ports["F_head"].depends_on == ("w_head",)
    assert ports["w_anvil"].depends_on == ()
    for name in ("F_head", "w_head", "v_head", "E_kin", "alpha"):
        assert ports[name].unit == ref[name].unit


@pytest.mark.parametrize("version", [2, 3])
def test_hammer_fmu_reproduces_rigid_ram_case(fmus: dict[int, Path], native: dict[str, np.ndarray], version: int) -> None:
    got = run(FMUComponent(fmus[version]))
    for name in RECORD:
        ref = native[name]
        scale = float(np.max(np.abs(ref))) or 1.0
        assert float(np.max(np.abs(got[name] - ref))) <= 1e-12 * scale, name
    # and it is still the closed form of test 3
    m = Hammer(**RIGID_CASE)
    m.setup(0.0)
    f_exact, _ = rigid_closed_form(m.model.m_ram, m.model.v0)
    assert refined_peak(got["time"], got["hammer.F_head"])[0] == pytest.approx(f_exact, rel=0.01)
