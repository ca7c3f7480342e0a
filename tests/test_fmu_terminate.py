"""An FMU that asks to end the run (Reference-FMU "Stair" behaviour at t = 9 s).

FMI 2: fmi2DoStep returns Discard and fmi2GetBooleanStatus(fmi2Terminated) is true; FMI 3:
fmi3DoStep sets terminateSimulation.  FMUComponent.do_step raises StopRequested with the
time up to which the FMU's results are valid, the same time at which fmpy's own
simulate_fmu ends the run; a Discard without the request stays an error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmu_helpers import build_stair_fmu

from cosim.errors import ComponentError, StopRequested
from cosim.fmi import FMUComponent

VERSIONS = (2, 3)


@pytest.fixture(scope="module")
def stair(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    d = tmp_path_factory.mktemp("stair")
    return {v: build_stair_fmu(d, v) for v in VERSIONS}


@pytest.mark.parametrize("version", VERSIONS)
def test_stair_fixture_is_valid(stair: dict, version: int) -> None:
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(stair[version])) == []


@pytest.mark.parametrize("version", VERSIONS)
def test_terminate_request_raises_stop_requested_at_its_time(stair: dict, version: int) -> None:
    from fmpy import simulate_fmu

    h = 0.5
    comp = FMUComponent(stair[version])
    comp.instance_name = "stair"
    comp.setup(0.0)
    comp.initialise()
    get = comp.make_getter(["counter"])
    times, counts = [0.0], [get()[0]]
    n = 0
    with pytest.raises(StopRequested) as info:
        while n < 100:
            comp.do_step(n * h, h)
            n += 1
            times.append(n * h)
            counts.append(get()[0])
    comp.terminate()
    assert info.value.time == 9.0
    assert "terminated by stair" in info.value.reason
    assert times[-1] == 9.0 and counts[-1] == 9.0  # every row up to the request is kept
    np.testing.assert_array_equal(counts, np.floor(times))
    if version == 2:
        # fmpy's own master ends the same FMU cleanly at the same time, with the same rows
        # (fmpy 0.3 raises on the FMI 3 Discard that carries terminateSimulation)
        ref = simulate_fmu(str(stair[version]), stop_time=20.0, step_size=h, output_interval=h, output=["counter"])
        assert ref["time"][-1] == pytest.approx(9.0, abs=1e-12)
        k = len(times)
        np.testing.assert_allclose(ref["time"][:k], times, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(ref["counter"][:k], counts)
        assert np.all(ref["counter"][k:] == 9.0)  # fmpy repeats the last row at the end


@pytest.mark.parametrize("version", VERSIONS)
def test_request_time_follows_the_parameter(stair: dict, version: int) -> None:
    comp = FMUComponent(stair[version], {"t_stop": 3.0})
    comp.setup(0.0)
    comp.initialise()
    for n in range(3):
        comp.do_step(float(n), 1.0)
    with pytest.raises(StopRequested) as info:
        comp.do_step(3.0, 1.0)
    assert info.value.time == 3.0
    comp.terminate()


def test_stop_requested_is_not_a_component_error() -> None:
    # a master that catches ComponentError as a failure must not treat the request as one
    assert not issubclass(StopRequested, ComponentError)


def test_unsupported_variables_are_named_not_dropped(stair: dict, tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    """FMI 3 Binary variables and String arrays are not ports: each is named in a warning
    and in ``unsupported``; the rest of the FMU works."""
    import zipfile

    src = stair[3]
    with zipfile.ZipFile(src) as z:
        md = z.read("modelDescription.xml").decode()
    extra = ('<Binary name="blob" valueReference="3" causality="output" variability="discrete" initial="exact">'
             '<Start value="00"/></Binary>'
             '<String name="counts" valueReference="4" causality="output" variability="discrete" initial="exact">'
             '<Dimension start="3"/><Start value="a"/><Start value="b"/><Start value="c"/></String>')
    md = md.replace("</ModelVariables>", extra + "</ModelVariables>")
    md = md.replace('<Output valueReference="2" dependencies=""/>',
                    '<Output valueReference="2" dependencies=""/><Output valueReference="3" dependencies=""/>'
                    '<Output valueReference="4" dependencies=""/>')
    path = tmp_path / "stair_extra.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(path, "w") as zout:
        for item in zin.infolist():
            zout.writestr(item, md if item.filename == "modelDescription.xml" else zin.read(item.filename))
    with caplog.at_level("WARNING", logger="cosim.fmu"):
        comp = FMUComponent(path)
    assert set(comp.ports) == {"t_stop", "counter"}
    assert [u.split(" ")[0] for u in comp.unsupported] == ["blob", "counts"]
    assert "Binary" in comp.unsupported[0] and "String arrays" in comp.unsupported[1]
    assert "'blob'" in caplog.text and "'counts'" in caplog.text
