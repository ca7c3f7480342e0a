"""Export a native component as an FMI 2.0 (pythonfmu) or FMI 3.0 (pythonfmu3) co-simulation FMU.

``export_fmu(Mass, "mass.fmu", fmi_version=2, parameters={"m": 2.0})`` writes a slave
script (a ``Fmi2Slave`` / ``Fmi3Slave`` subclass) that constructs the native component and
forwards the FMI calls to the component contract:

* FMI parameters = the component's parameters (start = the component's values merged with
  ``parameters=``), settable before initialisation; the component is constructed with them
  at enterInitializationMode and ``setup(start_time)`` is called there;
* exitInitializationMode -> ``initialise()``; doStep -> ``do_step(t, h)``; terminate ->
  ``terminate()``;
* outputs with direct feedthrough: ``evaluate()`` runs before they are read whenever an
  input was set (or the state advanced) since the last evaluation;
* getFMUstate/setFMUstate -> ``get_state()`` / ``set_state()`` (not serialisable).

Ports become FMI variables with causality, variability, unit, description and start.
Array ports are FMI 3 arrays (``Float64`` with ``Dimension``) or, in FMI 2, flattened
scalars ``name[i]`` (row-major; :class:`cosim.fmu.FMUComponent` regroups them).
pythonfmu writes neither FMI 2 units nor output dependencies, so modelDescription.xml is
rewritten inside the zip: UnitDefinitions + ``unit`` attributes, ModelStructure output
``dependencies`` from ``depends_on`` (``()`` -> empty list, ``None`` -> attribute omitted,
meaning all inputs), FMI 2 InitialUnknowns, and ``canGetAndSetFMUstate``.

What the FMU carries and what a host needs
------------------------------------------
The FMU's resources hold the slave script, pythonfmu's Python runtime, the cosim core
(``cosim/__init__.py``, ``component.py``, ``ports.py``, ``errors.py`` plus any further
``cosim`` module the bundled code imports, found by scanning its imports) and the whole
``components`` package (``.py`` and data files); a component class defined elsewhere has
its module file bundled too.  The project itself need not be installed in the host; if
the host can import ``cosim`` / ``components`` itself, its own copies are used (so the
behaviour does not depend on import order, and nothing is imported from the extracted
FMU directory that a host may delete while the process lives on).

The host must provide a CPython (3.11 tested) with numpy, scipy and attrs importable:

* Python hosts (fmpy, libcosimpy, this project): nothing else; the interpreter is the
  host's own, so the *host's* numpy/scipy/attrs are used.
* Non-Python hosts (libcosim's C library or ``cosim`` CLI, OMSimulator, ...): pythonfmu's
  binary leaves the Python C API (``_Py_NoneStruct``, ``PyList_New`` ...) undefined, so
  loading the FMU fails with "undefined symbol" unless libpython is loaded first.  What
  works here (tested with a C program on libcosimc, tests/fixtures/c_host)::

      LD_PRELOAD=$LIBDIR/libpython3.11.so.1.0   # sysconfig LIBDIR / INSTSONAME
      PYTHONHOME=<sys.base_prefix of that Python>
      PYTHONPATH=<a site-packages with numpy, scipy, attrs>   # e.g. a venv's; .pth
                                                              # files there are not run

* FMI 3 (pythonfmu3): the start time of enterInitializationMode is not passed on to the
  Python slave by pythonfmu3 0.3, so ``setup`` receives 0.0 there.
"""

from __future__ import annotations

import inspect
import io
import re
import shutil
import sys
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from .component import Component
from .errors import ParameterError
from .ports import Causality, Port, Variability, VarType

__all__ = ["export_fmu"]

_PROJECT_ROOT = Path(__file__).resolve().parent.parent
_COSIM_DIR = Path(__file__).resolve().parent
_CORE = ("__init__", "component", "ports", "errors")
_IMPORT_RE = re.compile(r"^\s*(?:from\s+cosim\.(\w+)|import\s+cosim\.(\w+)|from\s+\.(\w+)\s+import|from\s+cosim\s+import\s+(.+))", re.M)


def export_fmu(
    component_or_class: Component | type[Component],
    path: str | Path,
    fmi_version: int = 2,
    parameters: dict[str, Any] | None = None,
) -> Path:
    """Export a native component (instance or class) as a co-simulation FMU at ``path``."""
    if fmi_version not in (2, 3):
        raise ValueError(f"export_fmu: fmi_version={fmi_version!r}; use 2 (pythonfmu) or 3 (pythonfmu3)")
    if isinstance(component_or_class, Component):
        cls = type(component_or_class)
        base = dict(component_or_class.parameters)
    elif isinstance(component_or_class, type) and issubclass(component_or_class, Component):
        cls = component_or_class
        base = {}
    else:
        raise TypeError(f"export_fmu: {component_or_class!r} is neither a Component nor a Component subclass")
    try:
        probe = component_or_class if isinstance(component_or_class, Component) else cls()
    except TypeError as exc:
        raise ParameterError(f"export_fmu: {cls.__name__}() needs arguments ({exc}); pass an instance instead") from exc
    known = [n for n, p in probe.ports.items() if p.causality is Causality.PARAMETER]
    for name in parameters or {}:
        if name not in known:
            import difflib

            close = difflib.get_close_matches(name, known, n=3, cutoff=0.5)
            hint = f"; did you mean {' or '.join(map(repr, close))}?" if close else f"; its parameters are {', '.join(known)}"
            raise ParameterError(f"export_fmu: {cls.__name__} has no parameter {name!r}{hint}")
    params = {**base, **(parameters or {})}
    instance = cls(**params)  # validates the values (ValueError naming component and parameter)
    ports = instance.ports
    spec = _spec(cls, ports, instance)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ident = cls.__name__
    module = f"cosim_slave_{ident}_{uuid.uuid4().hex[:8]}"
    with tempfile.TemporaryDirectory(prefix="cosim_export_") as tmp:
        tmp_dir = Path(tmp)
        script = tmp_dir / f"{module}.py"
        script.write_text(_slave_source(ident, spec, fmi_version))
        project_files = _bundle(cls, tmp_dir / "bundle")
        out_dir = tmp_dir / "out"
        out_dir.mkdir()
        # the builders import the slave script in this process (and pythonfmu leaves its
        # folder on sys.path): restore both afterwards
        saved_path = sys.path[:]
        try:
            if fmi_version == 2:
                from pythonfmu.builder import FmuBuilder

                built = FmuBuilder.build_FMU(script, dest=out_dir, project_files=project_files)
            else:
                from pythonfmu3.builder import FmuBuilder as Fmu3Builder

                built = Fmu3Builder.build_FMU(script, dest=out_dir, project_files=project_files)
        finally:
            sys.path[:] = saved_path
            sys.modules.pop(module, None)
        _postprocess(Path(built), path, spec, fmi_version, cls)
    return path


# --------------------------------------------------------------------------- spec
def _spec(cls: type, ports: dict[str, Port], instance: Component) -> dict[str, Any]:
    out = []
    for name, p in ports.items():
        if p.causality is Causality.PARAMETER:
            start = getattr(instance, name)
        else:
            start = p.start
        if p.shape:
            start = np.broadcast_to(np.asarray(start, dtype=float), p.shape).reshape(-1).tolist()
        elif start is None:
            start = {VarType.REAL: 0.0, VarType.INTEGER: 0, VarType.BOOLEAN: False, VarType.STRING: ""}[p.type]
        elif p.type is VarType.REAL:
            start = float(start)
        elif p.type is VarType.INTEGER:
            start = int(start)
        elif p.type is VarType.BOOLEAN:
            start = bool(start)
        else:
            start = str(start)
        out.append(
            {
                "name": name,
                "causality": p.causality.value,
                "variability": (p.variability or Variability.CONTINUOUS).value,
                "type": p.type.value,
                "shape": list(p.shape),
                "unit": p.unit,
                "description": p.description,
                "start": start,
                "depends_on": None if p.depends_on is None else list(p.depends_on),
                "min": p.min,
                "max": p.max,
            }
        )
    return {
        "module": cls.__module__,
        "cls": cls.__name__,
        "description": (getattr(cls, "description", "") or (cls.__doc__ or "").strip().split("\n")[0]),
        "evaluates": type(instance).evaluate is not Component.evaluate,
        "ports": out,
    }


def _slave_source(ident: str, spec: dict[str, Any], fmi_version: int) -> str:
    header = _SLAVE2_HEADER if fmi_version == 2 else _SLAVE3_HEADER
    base = "Fmi2Slave" if fmi_version == 2 else "Fmi3Slave"
    return (
        _SLAVE_PRELUDE.replace("@SPEC@", repr(spec))
        + header
        + _SLAVE_COMMON
        + (_SLAVE2_TAIL if fmi_version == 2 else _SLAVE3_TAIL)
        + f"\n\nclass {ident}(_CosimAdapter, {base}):\n    pass\n"
    )


# --------------------------------------------------------------------------- bundling
def _cosim_deps(files: list[Path]) -> set[str]:
    """cosim modules imported (transitively) by ``files`` beyond the core four."""
    need = set(_CORE)
    todo = list(files) + [_COSIM_DIR / f"{m}.py" for m in _CORE]
    seen: set[Path] = set()
    lazy = {"System": "system", "Result": "result", "FMUComponent": "fmu", "export_fmu": "export", "run_isolated": "testing"}
    while todo:
        f = todo.pop()
        if f in seen or not f.exists():
            continue
        seen.add(f)
        in_cosim = f.parent == _COSIM_DIR
        for m in _IMPORT_RE.finditer(f.read_text(encoding="utf-8", errors="replace")):
            mods = []
            if m.group(1) or m.group(2):
                mods.append(m.group(1) or m.group(2))
            elif m.group(3) and in_cosim:
                mods.append(m.group(3))
            elif m.group(4):
                for name in re.split(r"[,\s()]+", m.group(4)):
                    if name in lazy:
                        mods.append(lazy[name])
                    elif (_COSIM_DIR / f"{name}.py").exists():
                        mods.append(name)
            for mod in mods:
                if mod not in need and (_COSIM_DIR / f"{mod}.py").exists():
                    need.add(mod)
                    todo.append(_COSIM_DIR / f"{mod}.py")
    return need


def _bundle(cls: type, where: Path) -> list[Path]:
    """Copy the project code the component needs into ``where``; return the project files."""
    where.mkdir(parents=True)
    files: list[Path] = []
    comp_src = _PROJECT_ROOT / "components"
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    if comp_src.is_dir():
        shutil.copytree(comp_src, where / "components", ignore=ignore)
        files.append(where / "components")
    scanned = list(comp_src.rglob("*.py")) if comp_src.is_dir() else []
    mod_file = Path(inspect.getfile(cls)).resolve()
    top = cls.__module__.split(".")[0]
    if top not in ("components", "cosim"):
        # a component defined outside the project packages: ship its module as a top-level file
        if "." in cls.__module__:
            raise ParameterError(
                f"export_fmu: {cls.__name__} lives in the package module {cls.__module__!r}; "
                "only classes in the components package or in a top-level module can be bundled"
            )
        shutil.copy2(mod_file, where / mod_file.name)
        files.append(where / mod_file.name)
        scanned.append(mod_file)
    (where / "cosim").mkdir()
    for mod in sorted(_cosim_deps(scanned)):
        shutil.copy2(_COSIM_DIR / f"{mod}.py", where / "cosim" / f"{mod}.py")
    files.append(where / "cosim")
    return files


# --------------------------------------------------------------------------- modelDescription
def _flat(p: dict[str, Any]) -> list[str]:
    if not p["shape"]:
        return [p["name"]]
    return [f"{p['name']}[{','.join(map(str, idx))}]" for idx in np.ndindex(*p["shape"])]


def _set_real_attrs(el: ET.Element, p: dict[str, Any]) -> None:
    if p["unit"]:
        el.set("unit", p["unit"])
    for key in ("min", "max"):
        if p[key] is not None:
            el.set(key, repr(float(p[key])))


def _postprocess(built: Path, dest: Path, spec: dict[str, Any], fmi_version: int, cls: type) -> None:
    with zipfile.ZipFile(built) as zin:
        entries = {i.filename: zin.read(i.filename) for i in zin.infolist()}
    root = ET.fromstring(entries["modelDescription.xml"])
    if spec["description"]:
        root.set("description", spec["description"])
    cs = root.find("CoSimulation")
    assert cs is not None
    state = "FMUstate" if fmi_version == 2 else "FMUState"  # FMI 3 capitalises the S
    cs.set(f"canGetAndSet{state}", "true")
    cs.set(f"canSerialize{state}", "false")
    # the slave takes any step size the host chooses (pythonfmu3 declares false)
    cs.set("canHandleVariableCommunicationStepSize", "true")
    ports = {p["name"]: p for p in spec["ports"]}
    units = sorted({p["unit"] for p in spec["ports"] if p["unit"] and p["type"] == "Real"})
    mv = root.find("ModelVariables")
    assert mv is not None
    if fmi_version == 2:
        svs = list(mv.findall("ScalarVariable"))
        index = {sv.get("name"): i + 1 for i, sv in enumerate(svs)}
        owner = {}
        for p in spec["ports"]:
            for fn in _flat(p):
                owner[fn] = p
        for sv in svs:
            p = owner[sv.get("name")]
            typ = sv.find("Real")
            if typ is not None:
                _set_real_attrs(typ, p)
        ms = root.find("ModelStructure")
        assert ms is not None
        for child in list(ms):
            ms.remove(child)
        outputs = [sv.get("name") for sv in svs if sv.get("causality") == "output"]
        if outputs:
            node = ET.SubElement(ms, "Outputs")
            for name in outputs:
                u = ET.SubElement(node, "Unknown", index=str(index[name]))
                deps = owner[name]["depends_on"]
                if deps is not None:
                    u.set("dependencies", " ".join(str(index[f]) for d in deps for f in _flat(ports[d])))
                    u.set("dependenciesKind", " ".join("dependent" for d in deps for _ in _flat(ports[d])))
            init = ET.SubElement(ms, "InitialUnknowns")
            for name in sorted(outputs, key=lambda n: index[n]):
                # no dependencies attribute: may depend on every known (FMI 2, 2.2.8)
                ET.SubElement(init, "Unknown", index=str(index[name]))
        if units:
            ud = ET.Element("UnitDefinitions")
            for u in units:
                ET.SubElement(ud, "Unit", name=u)
            root.insert(list(root).index(cs) + 1, ud)
    else:
        vr_of = {}
        for el in mv:
            vr_of[el.get("name")] = el.get("valueReference")
            p = ports.get(el.get("name"))
            if p is not None and el.tag == "Float64":
                _set_real_attrs(el, p)
        ms = root.find("ModelStructure")
        assert ms is not None
        for out in ms.findall("Output"):
            name = next(n for n, vr in vr_of.items() if vr == out.get("valueReference"))
            deps = ports[name]["depends_on"]
            if deps is not None:
                out.set("dependencies", " ".join(vr_of[d] for d in deps))
                out.set("dependenciesKind", " ".join("dependent" for _ in deps))
        old = root.find("UnitDefinitions")
        if old is not None:
            root.remove(old)
        if units:
            ud = ET.Element("UnitDefinitions")
            for u in units:
                ET.SubElement(ud, "Unit", name=u)
            root.insert(list(root).index(cs) + 1, ud)
    ET.indent(root)
    buf = io.BytesIO()
    ET.ElementTree(root).write(buf, encoding="UTF-8", xml_declaration=True)
    entries["modelDescription.xml"] = buf.getvalue()
    tmp = dest.with_suffix(dest.suffix + ".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
        for name, data in entries.items():
            zout.writestr(name, data)
    tmp.replace(dest)


# --------------------------------------------------------------------------- slave template
_SLAVE_PRELUDE = '''"""FMU slave generated by cosim.export: a native pilecosim component behind FMI."""
import importlib
import os
import sys

_RES = os.path.dirname(os.path.abspath(__file__))


def _prefer_host(pkg):
    """Use the host's own copy of a project package if it has one (whatever the import
    order, and so that nothing is imported from this FMU's extracted directory, which the
    host may delete while the process lives on); the bundled copy is the fallback."""
    import importlib.util

    if pkg in sys.modules:
        return
    saved = sys.path[:]
    sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _RES]
    try:
        try:
            found = importlib.util.find_spec(pkg) is not None
        except ImportError:  # a finder that refuses the host's copy: use the bundled one
            found = False
        if found:
            importlib.import_module(pkg)
    finally:
        sys.path[:] = saved


for _pkg in ("cosim", "components"):
    _prefer_host(_pkg)
if _RES not in sys.path:
    sys.path.insert(0, _RES)

import numpy as np

SPEC = @SPEC@
'''

_SLAVE2_HEADER = '''
from pythonfmu import Fmi2Slave, Fmi2Causality, Fmi2Variability
from pythonfmu.variables import Real, Integer, Boolean, String

_CAUS = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
         "output": Fmi2Causality.output, "local": Fmi2Causality.local}
_VARI = {v: getattr(Fmi2Variability, v) for v in ("constant", "fixed", "tunable", "discrete", "continuous")}
_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_KIND = {"Real": "real", "Integer": "integer", "Boolean": "boolean", "String": "string"}
'''

_SLAVE3_HEADER = '''
from pythonfmu3 import Fmi3Slave, Fmi3Causality, Fmi3Variability, Fmi3StepResult
from pythonfmu3.variables import Float64, Int32, Boolean, String, Dimension

_CAUS = {"parameter": Fmi3Causality.parameter, "input": Fmi3Causality.input,
         "output": Fmi3Causality.output, "local": Fmi3Causality.local}
_VARI = {v: getattr(Fmi3Variability, v) for v in ("constant", "fixed", "tunable", "discrete", "continuous")}
_TYPES = {"Real": Float64, "Integer": Int32, "Boolean": Boolean, "String": String}
_KIND = {"Real": "float64", "Integer": "int32", "Boolean": "boolean", "String": "string"}
'''

_SLAVE_COMMON = '''

class _CosimAdapter:
    """Forwards FMI calls to the native component (see cosim.export)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        mod = importlib.import_module(SPEC["module"])
        self._cls = getattr(mod, SPEC["cls"])
        self.description = SPEC["description"] or None
        self._comp = None
        self._t0 = 0.0
        self._time = 0.0
        self._dirty = True
        self._values = {}
        self._ports = {p["name"]: p for p in SPEC["ports"]}
        for p in SPEC["ports"]:
            start = p["start"]
            self._values[p["name"]] = np.array(start, dtype=float).reshape(p["shape"]) if p["shape"] else start
        # value reference -> (port name, flat index or None); kind -> value references
        self._where = []
        self._feedthrough = set()
        self._register()

    # ------------------------------------------------------------ value plumbing
    def _read(self, vr):
        name, idx = self._where[vr]
        if name is None:
            return self._time
        src = self._comp if self._comp is not None and self._ports[name]["causality"] != "parameter" else None
        value = getattr(src, name) if src is not None else self._values[name]
        if idx is None:
            return value
        if idx == -1:
            return np.asarray(value, dtype=float).reshape(-1).tolist()
        return float(np.asarray(value).reshape(-1)[idx])

    def _write(self, vr, value):
        name, idx = self._where[vr]
        port = self._ports[name]
        comp = self._comp
        if port["causality"] == "parameter":
            if idx is None:
                self._values[name] = value
            elif idx == -1:
                self._values[name] = np.array(value, dtype=float).reshape(port["shape"])
            else:
                self._values[name].reshape(-1)[idx] = value
            if comp is not None:
                # a tunable parameter changed after set-up: validated by the component
                setattr(comp, name, self._values[name] if idx is None else self._values[name].copy())
            return
        if comp is None:
            target = self._values
            if idx is None:
                target[name] = value
            elif idx == -1:
                target[name] = np.array(value, dtype=float).reshape(port["shape"])
            else:
                target[name].reshape(-1)[idx] = value
        elif idx is None:
            setattr(comp, name, value)
        elif idx == -1:
            getattr(comp, name)[...] = np.asarray(value, dtype=float).reshape(port["shape"])
        else:
            getattr(comp, name).reshape(-1)[idx] = value
        self._dirty = True

    def _get(self, vrs):
        if self._dirty and self._comp is not None and SPEC["evaluates"] and not self._feedthrough.isdisjoint(vrs):
            self._comp.evaluate()
            self._dirty = False
        read = self._read
        return [read(vr) for vr in vrs]

    def _set(self, vrs, values):
        write = self._write
        for vr, v in zip(vrs, values):
            write(vr, v)

    # ------------------------------------------------------------ life cycle
    def _construct(self):
        params = {n: (v.copy() if isinstance(v, np.ndarray) else v) for n, v in self._values.items()
                  if self._ports[n]["causality"] == "parameter"}
        comp = self._cls(**params)
        comp.instance_name = self.instance_name
        comp.setup(self._t0)
        # inputs set before initialisation (in the instantiated state) take effect now
        for name, p in self._ports.items():
            if p["causality"] == "input":
                v = self._values[name]
                if isinstance(v, np.ndarray):
                    getattr(comp, name)[...] = v
                else:
                    setattr(comp, name, v)
        self._comp = comp
        self._dirty = True

    def enter_initialization_mode(self):
        self._construct()

    def exit_initialization_mode(self):
        self._comp.initialise()
        self._dirty = True

    def terminate(self):
        if self._comp is not None:
            self._comp.terminate()

    def _get_fmu_state(self):
        return {"comp": self._comp.get_state() if self._comp is not None else None,
                "values": {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self._values.items()}}

    def _set_fmu_state(self, state):
        if state["comp"] is not None:
            self._comp.set_state(state["comp"])
        self._values = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in state["values"].items()}
        self._dirty = True
'''

_SLAVE2_TAIL = '''
    def _register(self):
        for p in SPEC["ports"]:
            shape = p["shape"]
            names = [p["name"]] if not shape else [
                p["name"] + "[" + ",".join(map(str, idx)) + "]" for idx in np.ndindex(*shape)]
            for k, fname in enumerate(names):
                vr = len(self._where)
                self._where.append((p["name"], k if shape else None))
                kwargs = dict(causality=_CAUS[p["causality"]], description=p["description"] or None,
                              variability=_VARI[p["variability"]])
                if p["causality"] in ("parameter", "input"):
                    kwargs["start"] = p["start"][k] if shape else p["start"]
                var = _TYPES[p["type"]](fname, getter=lambda vr=vr: self._read(vr), setter=lambda v, vr=vr: self._write(vr, v), **kwargs)
                self.register_variable(var)
                if p["causality"] == "output" and p["depends_on"] != []:
                    self._feedthrough.add(vr)

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t0 = float(start_time)

    def do_step(self, current_time, step_size):
        self._comp.do_step(current_time, step_size)
        self._time = current_time + step_size
        self._dirty = True
        return True

    def get_real(self, vrs):
        return self._get(vrs)

    def get_integer(self, vrs):
        return [int(v) for v in self._get(vrs)]

    def get_boolean(self, vrs):
        return [bool(v) for v in self._get(vrs)]

    def get_string(self, vrs):
        return [str(v) for v in self._get(vrs)]

    def set_real(self, vrs, values):
        self._set(vrs, values)

    def set_integer(self, vrs, values):
        self._set(vrs, [int(v) for v in values])

    def set_boolean(self, vrs, values):
        self._set(vrs, [bool(v) for v in values])

    def set_string(self, vrs, values):
        self._set(vrs, [str(v) for v in values])
'''

_SLAVE3_TAIL = '''
    def _register(self):
        self._sizes = []
        for p in SPEC["ports"]:
            shape = p["shape"]
            vr = len(self._where)
            self._where.append((p["name"], -1 if shape else None))
            self._sizes.append(int(np.prod(shape)) if shape else 1)
            kwargs = dict(causality=_CAUS[p["causality"]], description=p["description"] or None,
                          variability=_VARI[p["variability"]])
            if p["causality"] in ("parameter", "input"):
                kwargs["start"] = p["start"]
            if shape:
                kwargs["dimensions"] = [Dimension(start=str(n)) for n in shape]
            if p["type"] == "Real" and p["unit"]:
                kwargs["unit"] = p["unit"]
            var = _TYPES[p["type"]](p["name"], getter=lambda vr=vr: self._read(vr), setter=lambda v, vr=vr: self._write(vr, v), **kwargs)
            self.register_variable(var)
            if p["causality"] == "output" and p["depends_on"] != []:
                self._feedthrough.add(vr)
        # FMI 3 requires exactly one independent variable
        vr = len(self._where)
        self._where.append((None, None))
        self._sizes.append(1)
        taken = {p["name"] for p in SPEC["ports"]}
        tname = next(n for n in ("time", "_time", "cosim_time") if n not in taken)
        self.register_variable(Float64(tname, causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous,
                                       description="simulation time",
                                       getter=lambda: self._time, setter=None))

    def do_step(self, current_time, step_size, no_set_fmu_state_prior=False):
        self._comp.do_step(current_time, step_size)
        self._time = current_time + step_size
        self._dirty = True
        return Fmi3StepResult()

    def _get_flat(self, vrs):
        out = []
        for vr, v in zip(vrs, self._get(vrs)):
            if self._where[vr][1] == -1:
                out.extend(v)
            else:
                out.append(v)
        return out

    def _set_flat(self, vrs, values):
        i = 0
        for vr in vrs:
            n = self._sizes[vr]
            if self._where[vr][1] == -1:
                self._write(vr, list(values[i:i + n]))
            else:
                self._write(vr, values[i])
            i += n

    def get_float64(self, vrs):
        return [float(v) for v in self._get_flat(vrs)]

    def get_int32(self, vrs):
        return [int(v) for v in self._get_flat(vrs)]

    def get_boolean(self, vrs):
        return [bool(v) for v in self._get_flat(vrs)]

    def get_string(self, vrs):
        return [str(v) for v in self._get_flat(vrs)]

    def set_float64(self, vrs, values):
        self._set_flat(vrs, [float(v) for v in values])

    def set_int32(self, vrs, values):
        self._set_flat(vrs, [int(v) for v in values])

    def set_boolean(self, vrs, values):
        self._set_flat(vrs, [bool(v) for v in values])

    def set_string(self, vrs, values):
        self._set_flat(vrs, [str(v) for v in values])
'''
