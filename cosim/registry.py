"""What the application declares to the framework: entry points and ``module:attribute`` specs.

The framework knows no application by name.  An application (a distribution) declares
what it offers in its package metadata, e.g. in ``pyproject.toml``::

    [project.entry-points."cosim.scenarios"]
    my_case = "mypkg.my_case:SCENARIO"

    [project.entry-points."cosim.commands"]
    my_tool = "mypkg.my_tool:register"

and the framework finds them with :mod:`importlib.metadata`, i.e. only once the
distribution is installed (``pip install`` or ``pip install -e``).  Anything not
registered is still reachable by an explicit ``module:attribute`` spec.
"""

from __future__ import annotations

import importlib
from importlib import metadata
from typing import Any

from .errors import ParameterError

__all__ = ["SCENARIO_GROUP", "COMMAND_GROUP", "entry_points", "load_object"]

#: entry points naming :class:`~cosim.scenario.Scenario` records
SCENARIO_GROUP = "cosim.scenarios"
#: entry points naming ``register(subparsers)`` callables that add ``cosim`` subcommands
COMMAND_GROUP = "cosim.commands"


def entry_points(group: str) -> list[metadata.EntryPoint]:
    """The entry points of ``group`` over every installed distribution, by name.

    A name declared twice (two distributions, or one found on two paths) keeps its
    first declaration, as :mod:`importlib.metadata` orders them.
    """
    seen: dict[str, metadata.EntryPoint] = {}
    for ep in metadata.entry_points(group=group):
        seen.setdefault(ep.name, ep)
    return [seen[name] for name in sorted(seen)]


def load_object(spec: str, what: str = "object") -> Any:
    """Import ``module:attribute`` (dots allowed in the attribute); clear errors otherwise."""
    if not isinstance(spec, str) or spec.count(":") != 1 or not all(spec.partition(":")[::2]):
        raise ParameterError(f"{spec!r}: name the {what} as module:attribute, e.g. mypkg.my_module:NAME")
    module_name, _, attr = spec.partition(":")
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise ParameterError(f"{spec!r}: cannot import module {module_name!r} ({exc})") from exc
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ParameterError(f"{spec!r}: module {module_name!r} has no attribute {attr!r}") from None
    return obj
