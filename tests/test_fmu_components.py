"""Every component class shipped in components/ exports as FMI 2 and FMI 3 and validates.

The classes are discovered (every Component subclass defined in a module of the
``components`` package), so a new component is covered without editing this file.  Each
class is exported once per FMI version with its default parameters; the checks are
fmpy's own validation and the port table read back from the FMU.  The assembly
(``HammerPile``, parameters named ``part.parameter``) is also run against its native self.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from pathlib import Path

import numpy as np
import pytest

import components
from cosim import Component, export_fmu
from cosim.fmi import FMUComponent
from cosim.ports import Causality
from cosim.testing import run_isolated

VERSIONS = (2, 3)
# the assembly's sleeve inputs are left free on purpose (no contact component here)
pytestmark = pytest.mark.filterwarnings("ignore::cosim.system.UnconnectedInputWarning")


def _component_classes() -> list[type[Component]]:
    found = []
    for info in pkgutil.iter_modules(components.__path__):
        module = importlib.import_module(f"components.{info.name}")
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if issubclass(obj, Component) and obj.__module__ == module.__name__ and not inspect.isabstract(obj):
                found.append(obj)
    return sorted(found, key=lambda c: f"{c.__module__}.{c.__qualname__}")


CLASSES = _component_classes()
IDS = [f"{c.__module__.split('.')[-1]}.{c.__name__}" for c in CLASSES]


def test_discovery_finds_the_shipped_components() -> None:
    names = {c.__name__ for c in CLASSES}
    assert {"Hammer", "Pile", "HammerPile", "Mass", "SpringDamper", "TwoMassOscillator", "DashpotPile"} <= names


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, int], Path]:
    """One export per (class, version), made when first asked for."""
    d = tmp_path_factory.mktemp("components")
    cache: dict[tuple[str, int], Path] = {}

    class Lazy(dict):
        def __missing__(self, key: tuple[str, int]) -> Path:
            cls = next(c for c, i in zip(CLASSES, IDS) if i == key[0])
            self[key] = export_fmu(cls, d / f"{key[0]}_fmi{key[1]}.fmu", key[1])
            return self[key]

    return Lazy(cache)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("cls", CLASSES, ids=IDS)
def test_component_exports_and_passes_fmpy_validation(exported: dict, cls: type, version: int) -> None:
    from fmpy.validation import validate_fmu

    fmu = exported[IDS[CLASSES.index(cls)], version]
    assert validate_fmu(str(fmu)) == []
    ports = FMUComponent(fmu).ports
    native = cls().ports
    assert set(ports) == set(native)
    for name, p in native.items():
        assert ports[name].causality is p.causality, name
        assert ports[name].unit == p.unit, name
        assert ports[name].shape == p.shape, name
        if p.causality is Causality.OUTPUT:
            assert ports[name].depends_on == p.depends_on, name


@pytest.mark.parametrize("version", VERSIONS)
def test_assembly_fmu_reproduces_the_native_assembly(exported: dict, version: int) -> None:
    from components.hammer_pile import HammerPile

    h, n = 1e-5, 200  # the first 2 ms of the blow: impact and the first wave down the pile
    rec = ["dut.hammer.F_head", "dut.pile.w_head", "dut.pile.v_head"]
    native = run_isolated(HammerPile(), step=h, stop_time=n * h, record=rec, progress=False)
    fmu = run_isolated(FMUComponent(exported["hammer_pile.HammerPile", version]), step=h, stop_time=n * h,
                       record=rec, progress=False)
    assert np.max(np.abs(native["dut.hammer.F_head"])) > 1e6  # the blow happened
    for name in rec:
        ref = np.asarray(native[name])
        assert np.max(np.abs(np.asarray(fmu[name]) - ref)) <= 1e-12 * np.max(np.abs(ref)), name


def test_assembly_parameters_are_set_by_their_fmi_names(tmp_path: Path) -> None:
    from components.hammer_pile import HammerPile

    native = HammerPile()
    length = native.parameters["pile.pile_length"] * 1.1
    fmu = export_fmu(HammerPile, tmp_path / "hp.fmu", 2, {"pile.pile_length": length})
    comp = FMUComponent(fmu)
    assert comp.parameters["pile.pile_length"] == pytest.approx(length, rel=1e-15)
    with pytest.raises(ValueError, match="pile.pile_lenght"):
        export_fmu(HammerPile, tmp_path / "bad.fmu", 2, {"pile.pile_lenght": 1.0})


def _names(port_names: list[str], ports: dict, version: int) -> list[str]:
    """FMI variable names of ports (FMI 2 flattens arrays to name[i], row-major)."""
    out = []
    for n in port_names:
        shape = ports[n].shape
        out += [f"{n}[{','.join(map(str, i))}]" for i in np.ndindex(*shape)] if (shape and version == 2) else [n]
    return out


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("cls", CLASSES, ids=IDS)
def test_model_structure_dependencies_are_exact(exported: dict, cls: type, version: int) -> None:
    """Outputs: the ports' depends_on; initial unknowns: depends_on, or every input for a
    class whose initialise() reads its inputs (static settling), as fmpy reads them back."""
    from fmpy import read_model_description

    md = read_model_description(str(exported[IDS[CLASSES.index(cls)], version]))
    native = cls()
    ports = native.ports
    inputs = [n for n, p in ports.items() if p.causality is Causality.INPUT]
    settles = type(native).initialise is not Component.initialise
    outputs = [n for n, p in ports.items() if p.causality is Causality.OUTPUT]

    def read(unknowns: list) -> dict[str, list[str] | None]:
        return {u.variable.name: None if u.dependencies is None else sorted(d.name for d in u.dependencies)
                for u in unknowns}

    expect_out: dict[str, list[str] | None] = {}
    expect_init: dict[str, list[str] | None] = {}
    for n in outputs:
        dep = ports[n].depends_on
        init = inputs if settles else dep
        for flat in _names([n], ports, version):
            expect_out[flat] = None if dep is None else sorted(_names(list(dep), ports, version))
            expect_init[flat] = None if init is None else sorted(_names(list(init), ports, version))
    assert read(md.outputs) == expect_out
    assert read(md.initialUnknowns) == expect_init


def test_two_mass_parts_have_no_initial_algebraic_loop(exported: dict) -> None:
    # the masses' positions are known at initialisation without any input: a master sorting
    # initial unknowns finds no loop through the spring (the masses do not settle)
    from fmpy import read_model_description

    for version in VERSIONS:
        md = read_model_description(str(exported["oscillator.Mass", version]))
        assert {u.variable.name: len(u.dependencies) for u in md.initialUnknowns} == {"x": 0, "v": 0}
