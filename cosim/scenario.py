"""Scenarios: named compositions that ``cosim run`` and the test-suite run.

A scenario is a module in the ``scenarios`` package exposing ``SCENARIO``, a
:class:`Scenario` record: a builder returning a :class:`~cosim.system.System`, the run
settings, the ports to record, and optionally a plot function and the key numbers the
test-suite asserts.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import attrs

from .errors import ParameterError
from .system import System

__all__ = ["Scenario", "load_scenario", "list_scenarios", "DEFAULT_SCENARIO"]

DEFAULT_SCENARIO = "single_blow"
FALLBACK_SCENARIO = "two_mass"


@attrs.frozen
class Scenario:
    """How to build and run one composition."""

    name: str
    description: str
    build: Callable[..., System]
    stop_time: float
    step: float
    record: Sequence[str] | None = None
    record_every: int = 1
    #: ``plot(result, directory) -> list[Path]`` writes figures
    plot: Callable[[Any, Path], list[Path]] | None = None
    #: ``key_numbers(result) -> dict`` of the figures a run is judged by
    key_numbers: Callable[[Any], Mapping[str, float]] | None = None
    #: keyword arguments ``build`` accepts, with defaults (for --param name=value)
    options: Mapping[str, Any] = attrs.field(factory=dict)

    def make(self, **options: Any) -> System:
        unknown = [k for k in options if k not in self.options]
        if unknown:
            import difflib

            hints = []
            for k in unknown:
                close = difflib.get_close_matches(k, list(self.options), n=2)
                hints.append(f"{k!r}" + (f" (did you mean {' or '.join(close)}?)" if close else ""))
            raise ParameterError(
                f"scenario {self.name!r}: unknown option(s) {', '.join(hints)}; "
                f"options are {', '.join(self.options) or 'none'}; component parameters are set as comp.param=value"
            )
        return self.build(**{**self.options, **options})


def list_scenarios() -> list[str]:
    import scenarios

    return sorted(m.name for m in pkgutil.iter_modules(scenarios.__path__) if not m.name.startswith("_"))


def load_scenario(name: str | None = None) -> Scenario:
    """The ``SCENARIO`` of ``scenarios.<name>`` (default: single_blow, else two_mass)."""
    available = list_scenarios()
    if name is None:
        name = DEFAULT_SCENARIO if DEFAULT_SCENARIO in available else FALLBACK_SCENARIO
    if name not in available:
        import difflib

        close = difflib.get_close_matches(name, available, n=2)
        hint = f"; did you mean {' or '.join(close)}?" if close else ""
        raise ParameterError(f"no scenario {name!r}{hint}; available: {', '.join(available)}")
    module = importlib.import_module(f"scenarios.{name}")
    scenario = getattr(module, "SCENARIO", None)
    if not isinstance(scenario, Scenario):
        raise ParameterError(f"scenarios/{name}.py defines no SCENARIO = Scenario(...)")
    return scenario
