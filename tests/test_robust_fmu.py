"""Broken FMUs give one named error, never a crash or a hang of the host.

Each case that reaches an FMU binary runs in a subprocess with a timeout: before these
checks, an FMI 2 FMU missing its resources crashed the host (exit 139) and an FMI 3 one
hung or crashed."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("pythonfmu")
pytest.importorskip("pythonfmu3")

from cosim.errors import ParameterError  # noqa: E402
from fmu_helpers import PROJECT_ONLY_FROM_FMU  # noqa: E402
from cosim.fmi.component import FMUComponent  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    from cosim.fmi.export import export_fmu
    from components.oscillator import Mass

    d = tmp_path_factory.mktemp("fmus")
    return {v: Path(export_fmu(Mass, d / f"mass{v}.fmu", fmi_version=v)) for v in (2, 3)}


def _without(src: Path, dst: Path, drop, edit=None) -> Path:
    """A copy of the FMU ``src`` without the members ``drop(name)`` selects."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            if drop(item.filename):
                continue
            data = zin.read(item.filename)
            if edit is not None and item.filename == "modelDescription.xml":
                data = edit(data.decode()).encode()
            zout.writestr(item, data)
    return dst


def _host(fmu: Path, isolated: bool = False) -> subprocess.CompletedProcess:
    """Set the FMU up in a fresh process (FMUComponent, or with ``isolated`` plain fmpy in a
    Python that cannot see the project) and report how it ended."""
    if isolated:
        code = (PROJECT_ONLY_FROM_FMU + "import fmpy\n"
                f"fmpy.simulate_fmu({str(fmu)!r}, stop_time=0.01, output_interval=0.001)")
        argv = [sys.executable, "-I", "-c", code]
    else:
        code = (f"import sys; sys.path.insert(0, {str(ROOT)!r})\n"
                "from cosim.fmi.component import FMUComponent\n"
                "from cosim.errors import CosimError\n"
                f"try:\n    FMUComponent({str(fmu)!r}).setup(0.0)\n"
                "except CosimError as exc:\n    print('ERROR', exc)")
        argv = [sys.executable, "-c", code]
    return subprocess.run(argv, capture_output=True, text=True, timeout=120, cwd="/")


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("what,drop,message", [
    ("resources", lambda n: n.startswith("resources/"), "resource resources/slavemodule.txt is missing"),
    ("slave", lambda n: n.startswith("resources/cosim_slave_"), r"resource resources/cosim_slave_Mass_"),
    ("binary", lambda n: n.startswith("binaries/"), "no binary for this platform: binaries/"),
])
def test_missing_parts_are_named_before_the_binary_runs(fmus, tmp_path, version, what, drop, message):
    broken = _without(fmus[version], tmp_path / f"no_{what}.fmu", drop)
    done = _host(broken)
    assert done.returncode == 0, (done.returncode, done.stderr[-500:])  # not 139 (crash), not a timeout
    assert done.stdout.startswith("ERROR") and f"FMU no_{what}.fmu" in done.stdout
    assert __import__("re").search(message, done.stdout), done.stdout


@pytest.mark.parametrize("version", [2, 3])
def test_exported_fmu_that_cannot_find_its_code_fails_instantiation_with_an_error_status(fmus, tmp_path, version):
    broken = _without(fmus[version], tmp_path / "no_code.fmu", lambda n: n.startswith("resources/cosim/"))
    done = _host(broken, isolated=True)
    assert done.returncode == 1, (done.returncode, done.stderr[-800:])  # fmpy's own error, no crash or hang
    assert "Failed to instantiate" in done.stderr
    assert "cosim FMU: the FMU cannot load its code: ModuleNotFoundError" in done.stderr


def test_intact_fmu_still_runs_in_a_python_without_the_project(fmus):
    for version in (2, 3):
        done = _host(fmus[version], isolated=True)
        assert done.returncode == 0, done.stderr[-800:]


def test_bad_start_attribute_and_missing_file_are_parameter_errors(fmus, tmp_path):
    broken = _without(fmus[2], tmp_path / "bad_start.fmu", lambda n: False,
                      edit=lambda xml: xml.replace('<Real start="1" unit="kg"', '<Real start="heavy" unit="kg"', 1))
    with pytest.raises(ParameterError, match=r"bad_start.fmu: variable 'm' has start='heavy'.*not a valid Real"):
        FMUComponent(broken)
    with pytest.raises(ParameterError, match="no FMU file"):
        FMUComponent(tmp_path / "nowhere.fmu")


@pytest.mark.parametrize("version", [2, 3])
def test_fmu_whose_guid_does_not_match_its_code_is_refused(fmus, tmp_path, version):
    """An exported FMU records the token it was built with; an edited description is refused
    before anything runs, naming both tokens (it used to run)."""
    import re

    attr = "guid" if version == 2 else "instantiationToken"

    def edit(xml: str) -> str:
        return re.sub(rf'{attr}="[^"]*"', f'{attr}="{{00000000-0000-0000-0000-000000000000}}"', xml, count=1)

    swapped = _without(fmus[version], tmp_path / f"swapped{version}.fmu", lambda n: False, edit=edit)
    comp = FMUComponent(swapped)
    with pytest.raises(ParameterError, match=rf"{attr} '\{{00000000-0000-0000-0000-000000000000\}}' does not match"):
        comp.setup(0.0)
    intact = FMUComponent(fmus[version])
    intact.setup(0.0)  # the untouched FMU still loads
    intact.terminate()
