"""First code an exported FMU runs (shipped as ``resources/cosim_fmu_boot.py``).

:func:`prefer_host` decides where the project packages are imported from before the
slave imports them: the host's own copy if it has one (whatever the import order, and so
that nothing is imported from the FMU's extracted directory, which a host may delete
while the process lives on), the FMU's bundled copy otherwise.  No project imports here:
this module runs before the project can be imported.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from collections.abc import Iterable

__all__ = ["prefer_host"]


def prefer_host(resources: str, packages: Iterable[str]) -> None:
    """Import each of ``packages`` from the host if it can; then put ``resources`` on sys.path."""
    resources = os.path.abspath(resources)
    for pkg in packages:
        if pkg in sys.modules:
            continue
        saved = sys.path[:]
        sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != resources]
        try:
            try:
                found = importlib.util.find_spec(pkg) is not None
            except ImportError:  # a finder that refuses the host's copy: use the bundled one
                found = False
            if found:
                importlib.import_module(pkg)
        finally:
            sys.path[:] = saved
    # the bundled copy only for what the host lacks: a host that has every package keeps
    # its sys.path as it was (each FMU it loads would otherwise leave a directory there)
    if any(pkg not in sys.modules for pkg in packages) and resources not in sys.path:
        sys.path.insert(0, resources)
    try:
        for pkg in packages:
            importlib.import_module(pkg)
        importlib.import_module("cosim.fmi.slave")
    except Exception as exc:  # noqa: BLE001 - whatever stops the code from loading
        _stand_in(f"the FMU cannot load its code: {type(exc).__name__}: {exc} (looked in the host's "
                  f"Python and in {resources}); export the FMU again or install pilecosim where it runs")


def _stand_in(reason: str) -> None:
    """Let the entry script define its slave class even though the project's code is
    missing, with a constructor that raises ``reason``: PythonFMU then reports a failed
    instantiation (an FMI error status) instead of crashing or hanging the host, as it
    does when the module defines no slave class."""
    import types

    class CodeUnavailable:
        def __init__(self, **kwargs: object) -> None:
            print(f"cosim FMU: {reason}", file=sys.stderr)
            raise ImportError(reason)

        def do_step(self, *args: object) -> bool:  # abstract in PythonFMU's base: never called
            return False

    refs: list[object] = []
    cosim = types.ModuleType("cosim")
    fmi = types.ModuleType("cosim.fmi")
    cosim.__path__, fmi.__path__ = [], []  # type: ignore[attr-defined]
    cosim.fmi = fmi  # type: ignore[attr-defined]
    for version in (2, 3):
        mod = types.ModuleType(f"cosim.fmi.slave_fmi{version}")
        setattr(mod, f"Fmi{version}CosimSlave", CodeUnavailable)
        mod.keep_namespace = refs.append  # type: ignore[attr-defined]  # as the real one: hold the namespace
        setattr(fmi, f"slave_fmi{version}", mod)
        sys.modules[mod.__name__] = mod
    for name in [n for n in sys.modules if n == "cosim" or n.startswith("cosim.")]:
        if not name.startswith("cosim.fmi.slave_fmi"):
            del sys.modules[name]
    sys.modules["cosim"], sys.modules["cosim.fmi"] = cosim, fmi
