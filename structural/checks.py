"""Validators for the physical records of :mod:`structural` (attrs field validators).

The numerics package must not depend on the co-simulation framework, so its records check
themselves here.  Every failure is a :class:`SpecError` (a ``ValueError``) whose message
names the record, the field, the value and what would be valid, e.g.
``Material.E = -1.0: expected a finite number > 0``.  Component wrappers turn these into
the framework's own parameter errors.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import attrs

__all__ = ["SpecError", "positive", "non_negative", "finite", "in_range", "fail"]


class SpecError(ValueError):
    """A physical record was built with a value outside its valid range."""


def fail(instance: Any, name: str, value: Any, valid: str) -> SpecError:
    """The error for field ``name`` of ``instance`` holding ``value``; ``valid`` says what would do."""
    owner = type(instance).__name__ if not isinstance(instance, str) else instance
    return SpecError(f"{owner}.{name} = {value!r}: expected {valid}")


def _number(instance: Any, attribute: attrs.Attribute, value: Any, valid: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            import numpy as np

            if isinstance(value, np.generic) and np.issubdtype(type(value), np.number):
                return float(value)
        except ImportError:  # pragma: no cover - numpy is a hard dependency
            pass
        raise fail(instance, attribute.name, value, valid)
    v = float(value)
    if not math.isfinite(v):
        raise fail(instance, attribute.name, value, valid)
    return v


def positive(instance: Any, attribute: attrs.Attribute, value: Any) -> None:
    """A finite number > 0."""
    if _number(instance, attribute, value, "a finite number > 0") <= 0:
        raise fail(instance, attribute.name, value, "a finite number > 0")


def non_negative(instance: Any, attribute: attrs.Attribute, value: Any) -> None:
    """A finite number >= 0."""
    if _number(instance, attribute, value, "a finite number >= 0") < 0:
        raise fail(instance, attribute.name, value, "a finite number >= 0")


def finite(instance: Any, attribute: attrs.Attribute, value: Any) -> None:
    """Any finite number."""
    _number(instance, attribute, value, "a finite number")


def in_range(low: float, high: float, *, low_open: bool = False, high_open: bool = False) -> Callable:
    """A finite number in [low, high]; ``low_open``/``high_open`` exclude the bound."""
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    valid = f"a finite number in {lo}{low!r}, {high!r}{hi}"

    def check(instance: Any, attribute: attrs.Attribute, value: Any) -> None:
        v = _number(instance, attribute, value, valid)
        if v < low or v > high or (low_open and v == low) or (high_open and v == high):
            raise fail(instance, attribute.name, value, valid)

    return check
