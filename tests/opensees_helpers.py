"""Build a template file in OpenSees (openseespy), independently of :mod:`structural.frame`.

Only the data (:class:`structural.template_model.TemplateSpec`) and the rigid-body masses
are shared; meshing, element matrices, offsets (``rigidLink beam`` constraints, since
OpenSees ignores joint offsets on its Timoshenko element), transformations, gravity loads
(OpenSees' own uniform element loads) and the solvers are OpenSees'.

Differences from our element that the comparison accounts for:

* OpenSees' consistent mass uses the torsion constant ``J`` for the twist inertia; ours uses
  the polar moment ``Ip`` (physically right for a plate girder, where ``J << Ip``).  A
  companion element with negligible stiffness and mass carries the missing ``rho (Ip - J)``
  twist inertia with the same consistent interpolation;
* OpenSees has no Rayleigh-Love axial inertia: our model is built with it off.
"""

from __future__ import annotations

import ctypes
import importlib.util
import os
from typing import Any

import numpy as np

__all__ = ["opensees", "build_template", "node_results"]


def opensees() -> Any:
    """Import ``openseespy.opensees`` (raises ImportError if it is not installed).

    The Linux wheel's bundled libraries must be loaded globally first; find them without
    importing the package (its ``__init__`` imports the extension).
    """
    spec = importlib.util.find_spec("openseespylinux")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("openseespy is not installed")
    lib = os.path.join(list(spec.submodule_search_locations)[0], "lib")
    pending = [os.path.join(lib, f) for f in sorted(os.listdir(lib)) if ".so" in f] if os.path.isdir(lib) else []
    for _ in range(len(pending) + 1):  # load in dependency order by retrying
        failed = []
        for path in pending:
            try:
                ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
            except OSError:
                failed.append(path)
        if not failed or len(failed) == len(pending):
            break
        pending = failed
    import openseespylinux.opensees as ops

    return ops


def build_template(ops: Any, spec: Any, refinement: int = 1, g: float = 9.81,
                   sleeve: str = "SP2", sleeve_load: tuple[float, ...] = (0.0,) * 6) -> dict[str, int]:
    """Create the model in ``ops`` (wiped first); return node tags by name.

    Loads (self-weight, buoyant, plus ``sleeve_load`` on the sleeve's centre) go into load
    pattern 1.
    """
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    mat = spec.material
    G = mat.E / (2 * (1 + mat.nu))
    factor = 1.0 - spec.water_density / mat.rho
    tags: dict[str, int] = {}
    coords: dict[int, np.ndarray] = {}

    def node(xyz: np.ndarray, name: str | None = None) -> int:
        tag = len(coords) + 1
        ops.node(tag, *map(float, xyz))
        coords[tag] = np.asarray(xyz, float)
        if name:
            tags[name] = tag
        return tag

    for name, (xyz, _) in spec.nodes.items():
        t = node(xyz, name)
        m, inertia = spec.body_mass(name)
        ops.mass(t, m, m, m, *map(float, inertia))
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    for name in spec.nodes:
        m, _ = spec.body_mass(name)
        ops.load(tags[name], 0.0, 0.0, m * g * factor, 0.0, 0.0, 0.0)
    ops.load(tags[sleeve], *map(float, sleeve_load))

    transf: dict[tuple, int] = {}
    n_ele = [0]

    def line(a: int, b: int, sec: Any, n: int) -> None:
        """``n`` Timoshenko elements from node a to node b, plus the twist-inertia companions."""
        pa, pb = coords[a], coords[b]
        ex = (pb - pa) / np.linalg.norm(pb - pa)
        vecxz = (0.0, 0.0, 1.0) if abs(ex[2]) < 0.999 else (1.0, 0.0, 0.0)
        key = tuple(np.round(ex, 12)) + vecxz
        if key not in transf:
            transf[key] = len(transf) + 1
            ops.geomTransf("Linear", transf[key], *vecxz)
        tt = transf[key]
        chain = [a] + [node(pa + (pb - pa) * k / n) for k in range(1, n)] + [b]
        rhoA = mat.rho * sec.A
        # local axes as OpenSees builds them from vecxz: y = vecxz x x, z = x x y
        ey = np.cross(vecxz, ex)
        ey /= np.linalg.norm(ey)
        ez = np.cross(ex, ey)
        w = np.array([0.0, 0.0, rhoA * g * factor])
        for i, j in zip(chain[:-1], chain[1:]):
            n_ele[0] += 1
            ops.element("ElasticTimoshenkoBeam", n_ele[0], i, j, mat.E, G, sec.A, sec.J, sec.Iy, sec.Iz,
                        sec.kappa_y * sec.A, sec.kappa_z * sec.A, tt, "-mass", rhoA, "-cMass")
            ops.eleLoad("-ele", n_ele[0], "-type", "-beamUniform", float(w @ ey), float(w @ ez), float(w @ ex))
            extra = mat.rho * (sec.Ip - sec.J)
            if extra > 0:
                n_ele[0] += 1
                tiny = 1e-9
                ops.element("ElasticTimoshenkoBeam", n_ele[0], i, j, 1e-6, 1e-6, tiny, extra, 1e-12, 1e-12,
                            tiny, tiny, tt, "-mass", tiny, "-cMass")

    for m in spec.members:
        a, b = tags[m.a], tags[m.b]
        ea = node(coords[a] + np.asarray(m.offset_a))
        eb = node(coords[b] + np.asarray(m.offset_b))
        ops.rigidLink("beam", a, ea)
        ops.rigidLink("beam", b, eb)
        line(ea, eb, spec.sections[m.section], m.elements * refinement)
    for j in spec.jacks:
        top = tags[j.node]
        base = node(coords[top] + np.array([0.0, 0.0, j.length]), j.base)
        ops.fix(base, 1, 1, 1, 0, 0, 0)
        end = node(coords[top] + np.array([0.0, 0.0, j.offset]))
        ops.rigidLink("beam", top, end)
        line(end, base, spec.sections[j.section], j.elements * refinement)
    return tags


def node_results(ops: Any, spec: Any, tags: dict[str, int], n_modes: int = 10) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Static displacements (6 per named node) under pattern 1, and the first frequencies (Hz)."""
    ops.constraints("Transformation")
    ops.numberer("RCM")
    ops.system("UmfPack")
    ops.test("NormDispIncr", 1e-12, 10)
    ops.algorithm("Linear")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
    if ops.analyze(1) != 0:
        raise RuntimeError("OpenSees static analysis failed")
    disp = {name: np.array(ops.nodeDisp(tags[name])) for name in spec.nodes}
    ops.wipeAnalysis()
    ops.constraints("Transformation")
    lam = np.array(ops.eigen("-fullGenLapack", n_modes))
    return disp, np.sqrt(lam) / (2 * np.pi)
