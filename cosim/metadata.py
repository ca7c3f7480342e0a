"""The metadata a run records: its set-up, every parameter, package versions, status."""

from __future__ import annotations

import sys
from importlib import metadata as md
from typing import Any

import numpy as np

__all__ = ["run_metadata", "versions", "jsonable"]

#: distributions whose versions every result records (the framework's own stack)
PACKAGES = ("pilecosim", "numpy", "scipy", "fmpy", "networkx", "attrs", "pythonfmu", "pythonfmu3", "h5py", "numba")


def versions() -> dict[str, str]:
    out = {"python": sys.version.split()[0]}
    for pkg in PACKAGES:
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def jsonable(value: Any) -> Any:
    """``value`` as JSON can hold it (arrays as lists, unknown objects as their repr)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.generic,)):
        return value.item()
    if isinstance(value, (int, float, str, bool)) or value is None:
        return value
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    return repr(value)


def run_metadata(system: Any, *, start_time: float, stop_time: float, step: float, n_steps: int,
                 record_every: int, scheme: str) -> dict[str, Any]:
    """The metadata dict of a run of ``system`` (``status="running"`` until the master ends it)."""
    comps = system.components
    meta: dict[str, Any] = {
        "system": system.name,
        "start_time": start_time,
        "stop_time": stop_time,
        "step": step,
        "n_steps": n_steps,
        "record_every": record_every,
        "scheme": scheme,
        "rates": dict(system.rates),
        "extrapolation": dict(system.extrapolation),
        "parameters": {n: {k: jsonable(v) for k, v in c.parameters.items()} for n, c in comps.items()},
        "components": {n: type(c).__name__ for n, c in comps.items()},
        "connections": [str(c) for c in system.connections],
        "versions": versions(),
        "status": "running",
    }
    free = getattr(system, "free_inputs", None)
    if free:
        meta["free_inputs"] = dict(free)
    return meta
