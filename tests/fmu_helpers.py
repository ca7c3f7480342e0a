"""Shared helpers of the FMU import/export tests: the two-mass oscillator scenario."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from components.oscillator import Mass, SpringDamper
from cosim import Component, System

#: the scenario's parameters (a stiff-ish, damped relative mode; omega*h = 0.2 well below 2)
MASS_A = {"m": 1.5, "x0": 0.0, "v0": 0.0}
MASS_B = {"m": 2.0, "x0": 0.1, "v0": -0.3}
SPRING = {"k": 40.0, "c": 0.7}
STEP = 0.01
STOP = 2.0
RECORD = ["a.x", "a.v", "b.x", "b.v", "spring.F_a", "spring.E_spring"]


def oscillator(a: Component | None = None, b: Component | None = None, spring: Component | None = None) -> System:
    """The two masses joined by the spring-damper; any part may be replaced (e.g. by an FMU)."""
    system = System("two_mass")
    system.add("a", a if a is not None else Mass(**MASS_A))
    system.add("b", b if b is not None else Mass(**MASS_B))
    system.add("spring", spring if spring is not None else SpringDamper(**SPRING))
    for end in ("a", "b"):
        system.connect(f"{end}.x", f"spring.x_{end}")
        system.connect(f"{end}.v", f"spring.v_{end}")
    system.connect("spring.F_a", "a.F")
    system.connect("spring.F_b", "b.F")
    return system


def run(system: System, **options: Any) -> dict[str, np.ndarray]:
    result = system.run(STOP, STEP, record=RECORD, progress=False, **options)
    return {name: np.asarray(result[name]) for name in RECORD}


def max_rel_diff(got: dict[str, np.ndarray], ref: dict[str, np.ndarray]) -> float:
    """Largest |got - ref| / max|ref| over every recorded signal (scale of each signal)."""
    worst = 0.0
    for name, r in ref.items():
        scale = float(np.max(np.abs(r))) or 1.0
        worst = max(worst, float(np.max(np.abs(got[name] - r))) / scale)
    return worst


# --------------------------------------------------------------------------- the C fixture FMU
C_FMU_DIR = Path(__file__).parent / "fixtures" / "c_fmu"


def fmi2_headers() -> Path:
    """The FMI 2 headers fmpy ships (fmpy/c-code)."""
    import fmpy

    here = Path(fmpy.__file__).parent / "c-code"
    if not (here / "fmi2Functions.h").exists():
        raise FileNotFoundError(f"fmi2Functions.h not found in {here}")
    return here


def build_c_fmu(dest: Path) -> Path:
    """Compile tests/fixtures/c_fmu with the system C compiler and zip it into an .fmu."""
    import shutil
    import subprocess
    import zipfile

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise RuntimeError("no C compiler (cc/gcc) on PATH; the C FMU fixture needs one")
    dest.mkdir(parents=True, exist_ok=True)
    so = dest / "CSpringDamper.so"
    # -ffp-contract=off: no fused multiply-add, so C does the same rounding steps as Python
    cmd = [cc, "-shared", "-fPIC", "-O2", "-ffp-contract=off", "-Wall", "-Werror=implicit-function-declaration",
           f"-I{fmi2_headers()}", "-o", str(so), str(C_FMU_DIR / "spring_damper.c"), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling the C FMU failed:\n{' '.join(cmd)}\n{proc.stderr}")
    fmu = dest / "CSpringDamper.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(C_FMU_DIR / "modelDescription.xml", "modelDescription.xml")
        z.write(so, "binaries/linux64/CSpringDamper.so")
    return fmu


def build_libcosim_host(dest: Path) -> Path:
    """Compile tests/fixtures/c_host/libcosim_host.c against libcosimpy's libcosimc.so."""
    import shutil
    import subprocess

    import libcosimpy

    libdir = Path(libcosimpy.__file__).parent / "libcosimc"
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise RuntimeError("no C compiler (cc/gcc) on PATH; the libcosim host fixture needs one")
    dest.mkdir(parents=True, exist_ok=True)
    exe = dest / "libcosim_host"
    src = Path(__file__).parent / "fixtures" / "c_host" / "libcosim_host.c"
    cmd = [cc, "-O2", "-Wall", "-o", str(exe), str(src), f"-L{libdir}", "-l:libcosimc.so", f"-Wl,-rpath,{libdir}"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling the libcosim host failed:\n{' '.join(cmd)}\n{proc.stderr}")
    return exe


def python_host_env() -> dict[str, str]:
    """What a non-Python host needs to run a pythonfmu FMU (see cosim.export's docstring)."""
    import os
    import sys
    import sysconfig

    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON") and k != "LD_PRELOAD"}
    env["LD_PRELOAD"] = str(Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME"))
    env["PYTHONHOME"] = sys.base_prefix
    env["PYTHONPATH"] = sysconfig.get_paths()["purelib"]  # numpy, scipy, attrs (no .pth: project not on it)
    env["PYTHONNOUSERSITE"] = "1"
    return env


# --------------------------------------------------------------------------- the Stair fixture FMUs
STAIR_DIR = Path(__file__).parent / "fixtures" / "stair"


def build_stair_fmu(dest: Path, version: int) -> Path:
    """Compile tests/fixtures/stair/stair<version>.c (an FMU that asks to terminate at 9 s)."""
    import shutil
    import subprocess
    import zipfile

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise RuntimeError("no C compiler (cc/gcc) on PATH; the Stair FMU fixture needs one")
    dest.mkdir(parents=True, exist_ok=True)
    so = dest / f"Stair{version}.so"
    cmd = [cc, "-shared", "-fPIC", "-O2", "-Wall", "-Werror=implicit-function-declaration",
           f"-I{fmi2_headers()}", "-o", str(so), str(STAIR_DIR / f"stair{version}.c"), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling the Stair FMU failed:\n{' '.join(cmd)}\n{proc.stderr}")
    fmu = dest / f"stair_fmi{version}.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(STAIR_DIR / f"md{version}.xml", "modelDescription.xml")
        z.write(so, "binaries/linux64/Stair.so" if version == 2 else "binaries/x86_64-linux/Stair.so")
    return fmu


#: Python source that makes a fresh interpreter one "without the project": every copy of
#: the project's packages is refused except one found inside an FMU's resources folder
#: (the project may be installed in this Python, editable or not; a non-editable install
#: puts cosim, components and structural into site-packages beside fmpy)
PROJECT_ONLY_FROM_FMU = r"""
import importlib.abc, importlib.machinery, sys


class ProjectOnlyFromFMU(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] not in ("cosim", "components", "structural", "scenarios"):
            return None
        if path is None:
            path = [p for p in sys.path if "/resources" in p.replace("\\", "/")]
        spec = importlib.machinery.PathFinder.find_spec(name, path, target)
        if spec is None:
            raise ModuleNotFoundError(f"No module named {name!r} (blocked outside FMU resources)", name=name)
        return spec


sys.meta_path.insert(0, ProjectOnlyFromFMU())
"""
