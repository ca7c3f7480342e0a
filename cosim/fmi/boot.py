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
    if resources not in sys.path:
        sys.path.insert(0, resources)
