"""FMI 3 arrays of every numeric type and Boolean as ports of an FMUComponent.

The C fixture ``tests/fixtures/arrays3`` has, per type, an input array in_T[3] and an output
out_T[3] = in_T + 1 (Boolean: not in_T; Int32: gain * in + 1 with a parameter array gain).
Such arrays are Real array ports: the values as floats, exact for every integer up to
2**53; setting a value that is not a whole number in the type's range (or not 0/1 for
Boolean) is refused naming the port.  Results are compared with a hand-written fmpy loop.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim import FMUComponent
from cosim.ports import VarType
from fmu_picky import build_fixture_fmu

DIR = Path(__file__).parent / "fixtures" / "arrays3"
TYPES = ["Float32", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64", "Boolean"]
#: inputs per type, at the edges of each range where that is exact in a float
INPUTS = {
    "Float32": [0.5, -2.25, 1e6], "Int8": [-128, 5, 126], "UInt8": [0, 7, 254], "Int16": [-32768, 3, 32766],
    "UInt16": [0, 9, 65534], "Int32": [-2 ** 31, 11, 2 ** 31 - 2], "UInt32": [0, 13, 2 ** 32 - 2],
    "Int64": [-2 ** 53, 17, 2 ** 53 - 2], "UInt64": [0, 19, 2 ** 53 - 2], "Boolean": [1, 0, 1],
}
GAIN = [1, -1, 1]


@pytest.fixture(scope="module")
def fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_fixture_fmu(DIR / "arrays3.c", DIR / "md3.xml", "Arrays3", 3,
                             tmp_path_factory.mktemp("arrays3") / "arrays3.fmu")


def test_every_numeric_and_boolean_array_is_a_port(fmu: Path) -> None:
    comp = FMUComponent(fmu)
    assert comp.unsupported == []
    for t in TYPES:
        for name in (f"in_{t}", f"out_{t}"):
            port = comp.ports[name]
            assert port.shape == (3,) and port.type is VarType.REAL
    assert comp.ports["gain_Int32"].shape == (3,)


def fmpy_reference(path: Path, n_steps: int, h: float) -> dict[str, list]:
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU3Slave(guid=getattr(md, "instantiationToken", None) or md.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="arrays")
    slave.instantiate()
    slave.enterInitializationMode(startTime=0.0)
    slave.setInt32([vr["gain_Int32"]], GAIN)
    slave.exitInitializationMode()
    for t in TYPES:
        values = [bool(v) for v in INPUTS[t]] if t == "Boolean" else INPUTS[t]
        getattr(slave, f"set{t}")([vr[f"in_{t}"]], values)
    for n in range(n_steps):
        slave.doStep(n * h, h)
    out = {t: list(getattr(slave, f"get{t}")([vr[f"out_{t}"]], nValues=3)) for t in TYPES}
    slave.terminate()
    slave.freeInstance()
    return out


def test_arrays_equal_a_hand_written_fmpy_loop(fmu: Path) -> None:
    from cosim import System

    ref = fmpy_reference(fmu, 3, 0.1)
    comp = FMUComponent(fmu, {"gain_Int32": np.array(GAIN, float)})
    system = System("arrays")
    system.add("a", comp)
    system.leave_free(*[f"a.in_{t}" for t in TYPES], reason="set by the test")
    # inputs through the component contract, before the run: held by the FMU
    comp.setup(0.0)
    for t in TYPES:
        comp.set(f"in_{t}", np.array(INPUTS[t], float))
    got = {t: comp.get(f"in_{t}") for t in TYPES}
    for t in TYPES:
        assert np.array_equal(got[t], np.array(INPUTS[t], float)), t
    comp.initialise()
    for n in range(3):
        comp.do_step(n * 0.1, 0.1)
    for t in TYPES:
        out = comp.get(f"out_{t}")
        assert np.array_equal(out, np.array(ref[t], float)), (t, out, ref[t])
    comp.terminate()
    # the expected values, independently: in + 1 (Int32: gain * in + 1, Boolean: not in)
    assert ref["UInt8"] == [1, 8, 255] and ref["Int32"] == [-2 ** 31 + 1, -10, 2 ** 31 - 1]
    assert ref["Boolean"] == [False, True, False] and ref["Int64"] == [-2 ** 53 + 1, 18, 2 ** 53 - 1]


@pytest.mark.parametrize("t, bad", [("UInt8", [0, 256, 1]), ("Int8", [-129, 0, 0]), ("Int32", [0.5, 0, 0]),
                                    ("Boolean", [2, 0, 1]), ("UInt64", [-1, 0, 0])])
def test_values_outside_the_type_are_refused_by_name(fmu: Path, t: str, bad: list) -> None:
    comp = FMUComponent(fmu)
    comp.instance_name = "arrays"
    comp.setup(0.0)
    try:
        with pytest.raises(ValueError, match=f"arrays \\(FMU arrays3.fmu\\).in_{t}: expected"):
            comp.set(f"in_{t}", np.array(bad, float))
    finally:
        comp.terminate()


def test_arrays_are_recorded_in_a_run(fmu: Path) -> None:
    from cosim import System

    system = System("arrays_run")
    system.add("a", FMUComponent(fmu))
    system.leave_free(*[f"a.in_{t}" for t in TYPES], reason="start values")
    result = system.run(0.3, 0.1, record=["a.out_UInt16", "a.out_Boolean"], progress=False)
    # inputs at their start (0 / false): out = 1 and true after the first step
    assert np.array_equal(np.asarray(result["a.out_UInt16"])[-1], [1, 1, 1])
    assert np.array_equal(np.asarray(result["a.out_Boolean"])[-1], [1, 1, 1])
