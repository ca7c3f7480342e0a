"""Scenarios: named compositions that ``cosim run`` and the test-suite run.

A scenario is a :class:`Scenario` record: a builder returning a
:class:`~cosim.system.System`, the run settings, the ports to record, and optionally a
plot function and the key numbers a run is judged by.  The framework does not know any
scenario by name: an application declares its scenarios as entry points of the group
``cosim.scenarios`` (see :mod:`cosim.registry`), each naming a ``Scenario``; exactly one
of them may say ``default=True``, the one ``cosim run`` runs without a name.  A scenario
that is not registered is named by its ``module:attribute`` spec.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import attrs

from .errors import ParameterError
from .registry import SCENARIO_GROUP, entry_points, load_object
from .system import System

__all__ = ["Scenario", "Quantity", "format_quantity", "load_scenario", "list_scenarios", "default_scenario"]


@attrs.frozen
class Scenario:
    """How to build and run one composition."""

    name: str
    description: str
    build: Callable[..., System]
    #: default stop time, s; or ``stop_time(**options) -> float`` when it depends on the case
    #: (e.g. long enough for a natural period the options change); read it with :meth:`stop`
    stop_time: float | Callable[..., float]
    step: float
    #: the ports ``cosim run`` records unless ``--record`` says otherwise (glob patterns;
    #: ``None``: every scalar output)
    record: Sequence[str] | None = None
    record_every: int = 1
    #: ``plot(result, directory) -> list[Path]`` writes figures
    plot: Callable[[Any, Path], list[Path]] | None = None
    #: ``key_numbers(result) -> dict`` of the figures a run is judged by; values may be
    #: :class:`Quantity` (a float with its unit), printed with the unit
    key_numbers: Callable[[Any], Mapping[str, float]] | None = None
    #: keyword arguments ``build`` accepts, with defaults (for --param name=value)
    options: Mapping[str, Any] = attrs.field(factory=dict)
    #: the scenario ``cosim run`` runs when given no name (at most one registered may say so)
    default: bool = False

    def stop(self, **options: Any) -> float:
        """The default stop time (s) of the case ``options`` (the scenario's defaults filled in)."""
        st = self.stop_time
        return float(st(**{**self.options, **options})) if callable(st) else float(st)

    def make(self, **options: Any) -> System:
        unknown = [k for k in options if k not in self.options]
        if unknown:
            hints = []
            for k in unknown:
                close = difflib.get_close_matches(k, list(self.options), n=2)
                hints.append(f"{k!r}" + (f" (did you mean {' or '.join(close)}?)" if close else ""))
            raise ParameterError(
                f"scenario {self.name!r}: unknown option(s) {', '.join(hints)}; "
                f"options are {', '.join(self.options) or 'none'}; component parameters are set as comp.param=value"
            )
        return self.build(**{**self.options, **options})


class Quantity(float):
    """A key number: a float that carries its SI unit and prints with it (``30 µs``)."""

    __slots__ = ("unit",)

    def __new__(cls, value: float, unit: str = "") -> "Quantity":
        obj = super().__new__(cls, value)
        obj.unit = unit
        return obj

    def __str__(self) -> str:
        return format_quantity(float(self), self.unit)

    def __repr__(self) -> str:
        return f"Quantity({float(self)!r}, {self.unit!r})"


#: units that take an SI prefix when printed (others, e.g. kg, rad, 1, print as given)
_PREFIXABLE = {"s", "m", "N", "J", "W", "Pa", "Hz", "N.m", "N.s", "m/s", "m/s2", "J/m", "N/m"}
_PREFIXES = {-9: "n", -6: "µ", -3: "m", 0: "", 3: "k", 6: "M", 9: "G"}


def format_quantity(value: float, unit: str = "", digits: int = 4) -> str:
    """``value`` with ``unit``, scaled to an SI prefix where the unit takes one.

    >>> format_quantity(3e-5, "s"), format_quantity(9.3e6, "N"), format_quantity(0.0021, "1")
    ('30 µs', '9.3 MN', '0.0021')
    """
    if unit in ("", "1", "-"):
        return f"{value:.{digits}g}"
    if unit == "%":
        return f"{value:.{digits}g} %"
    if unit in _PREFIXABLE and math.isfinite(value) and value != 0.0:
        exp = max(-9, min(9, 3 * math.floor(math.log10(abs(value)) / 3)))
        return f"{value / 10.0**exp:.{digits}g} {_PREFIXES[exp]}{unit}"
    return f"{value:.{digits}g} {unit}"


# ---------------------------------------------------------------------------- registry
_NOT_REGISTERED = (
    "no scenario is registered (entry-point group {group!r}): the application that declares its "
    "scenarios is not installed; install it (e.g. `pip install -e .` in its checkout), or name a "
    "scenario as module:attribute, e.g. `cosim run mypkg.my_scenario:SCENARIO`"
)


def nothing_registered(what: str) -> ParameterError:
    """The error for ``what`` (e.g. "no default scenario") when no scenario is registered."""
    return ParameterError(f"{what}: " + _NOT_REGISTERED.format(group=SCENARIO_GROUP))


def list_scenarios() -> list[str]:
    """Names of the registered scenarios (entry points of ``cosim.scenarios``)."""
    return [ep.name for ep in entry_points(SCENARIO_GROUP)]


def _check(obj: Any, where: str) -> Scenario:
    if not isinstance(obj, Scenario):
        raise ParameterError(f"{where} is {type(obj).__name__}, not a cosim.scenario.Scenario record")
    return obj


def load_scenario(spec: str | None = None) -> Scenario:
    """The scenario registered as ``spec``, or named by a ``module:attribute`` spec.

    ``None`` gives the registered default (:func:`default_scenario`).
    """
    if spec is None:
        return default_scenario()
    if ":" in spec:
        return _check(load_object(spec, "scenario"), f"scenario {spec!r}")
    eps = {ep.name: ep for ep in entry_points(SCENARIO_GROUP)}
    if not eps:
        raise nothing_registered(f"cannot find scenario {spec!r}")
    if spec not in eps:
        close = difflib.get_close_matches(spec, list(eps), n=2)
        hint = f"; did you mean {' or '.join(close)}?" if close else ""
        raise ParameterError(f"no scenario {spec!r}{hint}; registered: {', '.join(eps)} "
                             "(or name one as module:attribute)")
    return _load_entry(eps[spec])


def _load_entry(ep: Any) -> Scenario:
    where = f"scenario {ep.name!r} (entry point {ep.name} = {ep.value!r})"
    try:
        obj = ep.load()
    except Exception as exc:
        raise ParameterError(f"{where} cannot be loaded: {type(exc).__name__}: {exc}") from exc
    scenario = _check(obj, where)
    if scenario.name != ep.name:
        raise ParameterError(f"{where} is named {scenario.name!r}; register it under its own name or rename it")
    return scenario


def default_scenario() -> Scenario:
    """The one registered scenario that says ``default=True``; a clear error otherwise."""
    eps = entry_points(SCENARIO_GROUP)
    if not eps:
        raise nothing_registered("no default scenario")
    defaults, broken = [], []
    for ep in eps:
        try:
            scenario = _load_entry(ep)
        except ParameterError as exc:
            broken.append(str(exc))
            continue
        if scenario.default:
            defaults.append(scenario)
    if len(defaults) == 1:
        return defaults[0]
    if defaults:
        raise ParameterError(
            f"{len(defaults)} registered scenarios say default=True ({', '.join(s.name for s in defaults)}); "
            "exactly one may be the default: set default=False on the others"
        )
    raise ParameterError(
        "no registered scenario says default=True; name one (registered: "
        f"{', '.join(ep.name for ep in eps)}) or mark one Scenario(default=True)"
        + ("".join(f"\n  - {b}" for b in broken))
    )
