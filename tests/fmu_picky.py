"""The step-rejection fixtures: the C FMU "Picky" (FMI 2 and 3, tests/fixtures/picky) and its
native twin :class:`Lag`, both a first-order lag that refuses steps above ``h_max``, and
:class:`Ramp`, a source whose output is the time; :func:`build_fixture_fmu` builds any of
the C fixtures."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path
from typing import Any

from cosim import Component, component
from cosim.errors import StepRejected
from cosim.ports import input_port, output_port, parameter
from fmu_helpers import fmi2_headers

PICKY_DIR = Path(__file__).parent / "fixtures" / "picky"


class CallLog(list):
    """(t, h) of every do_step call; survives the master's state restore (not copied)."""

    def __deepcopy__(self, memo: dict) -> "CallLog":
        return self


@component
class Lag(Component):
    """x' = (u - x) / tau by forward Euler per step; refuses steps above h_max (as Picky)."""

    h_max: float = parameter(0.03, unit="s", description="longest step accepted")
    tau: float = parameter(1.0, unit="s", description="time constant")
    x0: float = parameter(1.0, unit="1", description="initial value")
    u: float = input_port(0.0, unit="1", description="input followed by x")
    x: float = output_port(0.0, unit="1", description="lagged value")

    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        self.x = self.x0
        self.calls = CallLog()

    def do_step(self, t: float, h: float) -> None:
        self.calls.append((t, h))
        if h > self.h_max * (1.0 + 1e-12):
            raise StepRejected(self._label(), f"step h = {h:g} s is above h_max = {self.h_max:g} s", time=t)
        self.x = self.x + h * ((self.u - self.x) / self.tau)


@component
class EstimatingLag(Lag):
    """The lag without refusals, but with an error estimate (h / h_max)^2 (above 1: retake)."""

    def do_step(self, t: float, h: float) -> None:
        self.calls.append((t, h))
        self._h = h
        self.x = self.x + h * ((self.u - self.x) / self.tau)

    def step_error(self) -> float:
        return (self._h / self.h_max) ** 2


@component
class Ramp(Component):
    """Output u = t (a state output: the time reached)."""

    u: float = output_port(0.0, unit="1", description="the time, as a number")

    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        self.u = start_time

    def do_step(self, t: float, h: float) -> None:
        self.u = t + h


def build_fixture_fmu(source: Path, model_description: Path, identifier: str, version: int, fmu: Path) -> Path:
    """Compile one C file of tests/fixtures against fmpy's FMI headers and zip it with its
    model description into ``fmu`` (binary named ``identifier``, FMI 2 or 3 layout)."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise RuntimeError(f"no C compiler (cc/gcc) on PATH; the {identifier} FMU fixture needs one")
    fmu.parent.mkdir(parents=True, exist_ok=True)
    so = fmu.with_suffix(".so")
    # -ffp-contract=off: no fused multiply-add, so C rounds as Python does (for native twins)
    cmd = [cc, "-shared", "-fPIC", "-O2", "-ffp-contract=off", "-Wall", "-Werror=implicit-function-declaration",
           f"-I{fmi2_headers()}", "-o", str(so), str(source)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling the {identifier} FMU failed:\n{' '.join(cmd)}\n{proc.stderr}")
    platform = "linux64" if version == 2 else "x86_64-linux"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(model_description, "modelDescription.xml")
        z.write(so, f"binaries/{platform}/{identifier}.so")
    return fmu


def build_picky_fmu(dest: Path, version: int) -> Path:
    """tests/fixtures/picky/picky<version>.c as ``dest``/picky_fmi<version>.fmu."""
    return build_fixture_fmu(PICKY_DIR / f"picky{version}.c", PICKY_DIR / f"md{version}.xml", "Picky", version,
                             dest / f"picky_fmi{version}.fmu")


def lag_system(lag: Any, name: str = "lag") -> Any:
    """The ramp driving a lag (native or FMU)."""
    from cosim import System

    system = System("ramp_lag")
    system.add("ramp", Ramp())
    system.add(name, lag)
    system.connect("ramp.u", f"{name}.u")
    return system
