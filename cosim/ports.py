"""Port declarations: the one description of a component's variables.

A :class:`Port` is a frozen record holding what FMI calls a scalar variable (or, for
FMI 3, an array variable): name, causality, variability, type, SI unit, start value,
description, bounds and, for outputs, the inputs it depends on directly (FMI
ModelStructure dependencies).  Native components declare their ports as attrs fields
made by :func:`parameter`, :func:`input_port`, :func:`output_port` and
:func:`local_port`; the FMU adapter builds the same records from a modelDescription.
Everything downstream (wiring checks, recording, FMU export) reads only these records.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from typing import Any

import attrs
import numpy as np

from .errors import ParameterError

__all__ = [
    "Causality",
    "Variability",
    "VarType",
    "Port",
    "parameter",
    "input_port",
    "output_port",
    "local_port",
    "positive",
    "non_negative",
    "in_range",
    "finite",
    "PORT_KEY",
]

PORT_KEY = "cosim_port"


class Causality(enum.Enum):
    PARAMETER = "parameter"
    INPUT = "input"
    OUTPUT = "output"
    LOCAL = "local"


class Variability(enum.Enum):
    CONSTANT = "constant"
    FIXED = "fixed"
    TUNABLE = "tunable"
    DISCRETE = "discrete"
    CONTINUOUS = "continuous"


class VarType(enum.Enum):
    REAL = "Real"
    INTEGER = "Integer"
    BOOLEAN = "Boolean"
    STRING = "String"

    @property
    def python_type(self) -> type:
        return {VarType.REAL: float, VarType.INTEGER: int, VarType.BOOLEAN: bool, VarType.STRING: str}[self]


def _as_shape(value: Any) -> tuple[int, ...]:
    return tuple(int(n) for n in value)


@attrs.frozen
class Port:
    """Declaration of one component variable.

    ``shape`` is ``()`` for a scalar; a non-empty shape makes a fixed-shape Real array.
    ``depends_on`` is meaningful for outputs only: the names of inputs whose value at the
    same instant the output depends on (direct feedthrough).  ``()`` marks a state output
    that depends on no input; ``None`` means "unknown, assume every input" (FMI's rule
    for an output listed without a dependencies attribute).
    """

    name: str
    causality: Causality
    type: VarType = VarType.REAL
    variability: Variability | None = None
    unit: str = ""
    start: Any = None
    description: str = ""
    shape: tuple[int, ...] = attrs.field(default=(), converter=_as_shape)
    min: float | None = None
    max: float | None = None
    depends_on: tuple[str, ...] | None = ()

    def __attrs_post_init__(self) -> None:
        if self.variability is None:
            default = {
                Causality.PARAMETER: Variability.FIXED,
                Causality.INPUT: Variability.CONTINUOUS if self.type is VarType.REAL else Variability.DISCRETE,
                Causality.OUTPUT: Variability.CONTINUOUS if self.type is VarType.REAL else Variability.DISCRETE,
                Causality.LOCAL: Variability.CONTINUOUS if self.type is VarType.REAL else Variability.DISCRETE,
            }[self.causality]
            object.__setattr__(self, "variability", default)
        if self.shape and self.type is not VarType.REAL:
            raise ValueError(f"port {self.name!r}: only Real ports may be arrays, got {self.type.value}")

    @property
    def size(self) -> int:
        return math.prod(self.shape) if self.shape else 1

    @property
    def is_array(self) -> bool:
        return bool(self.shape)

    @property
    def is_state_output(self) -> bool:
        return self.causality is Causality.OUTPUT and self.depends_on == ()

    def describe(self) -> str:
        shape = f"[{','.join(map(str, self.shape))}]" if self.shape else ""
        return f"{self.name}{shape} ({self.causality.value}, {self.type.value}, unit={self.unit or '-'})"

    def flat_names(self) -> list[str]:
        """Scalar names of this port as FMI 2 sees them: ``name`` or ``name[i]`` (row-major)."""
        if not self.shape:
            return [self.name]
        return [f"{self.name}[{','.join(map(str, idx))}]" for idx in np.ndindex(*self.shape)]


# --------------------------------------------------------------------------- validators
def _numbers(instance: Any, attribute: attrs.Attribute, value: Any, valid: str) -> np.ndarray:
    """``value`` as a float array; ParameterError for a non-number, or an array for a scalar port."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(_bad(instance, attribute, value, valid)) from None
    meta = attribute.metadata.get(PORT_KEY)
    if arr.ndim and meta is not None and meta.shape == ():
        raise ParameterError(_bad(instance, attribute, value, f"a scalar: {valid}"))
    return arr


def positive(instance: Any, attribute: attrs.Attribute, value: Any) -> None:
    """attrs validator: strictly positive finite number (or array of them)."""
    arr = _numbers(instance, attribute, value, "a finite value > 0")
    if not (np.all(np.isfinite(arr)) and np.all(arr > 0)):
        raise ParameterError(_bad(instance, attribute, value, "a finite value > 0"))


def non_negative(instance: Any, attribute: attrs.Attribute, value: Any) -> None:
    """attrs validator: finite number >= 0 (or array of them)."""
    arr = _numbers(instance, attribute, value, "a finite value >= 0")
    if not (np.all(np.isfinite(arr)) and np.all(arr >= 0)):
        raise ParameterError(_bad(instance, attribute, value, "a finite value >= 0"))


def finite(instance: Any, attribute: attrs.Attribute, value: Any) -> None:
    """attrs validator: finite number (or array of them)."""
    if not np.all(np.isfinite(_numbers(instance, attribute, value, "a finite number"))):
        raise ParameterError(_bad(instance, attribute, value, "a finite number"))


def in_range(low: float, high: float, *, low_open: bool = False, high_open: bool = False) -> Callable:
    """attrs validator factory: ``low <= value <= high`` (ends open on request)."""

    def check(instance: Any, attribute: attrs.Attribute, value: Any) -> None:
        lb = "(" if low_open else "["
        hb = ")" if high_open else "]"
        valid = f"a value in {lb}{low:g}, {high:g}{hb}"
        arr = _numbers(instance, attribute, value, valid)
        ok = np.all(np.isfinite(arr))
        ok = ok and np.all(arr > low if low_open else arr >= low)
        ok = ok and np.all(arr < high if high_open else arr <= high)
        if not ok:
            raise ParameterError(_bad(instance, attribute, value, valid))

    return check


def _bad(instance: Any, attribute: attrs.Attribute, value: Any, valid: str) -> str:
    meta = attribute.metadata.get(PORT_KEY)
    unit = f" {meta.unit}" if meta is not None and meta.unit else ""
    owner = getattr(instance, "instance_name", None) or type(instance).__name__
    return f"{owner}: parameter {attribute.name!r} = {value!r}{unit} is invalid; expected {valid}"


# --------------------------------------------------------------------------- field factories
@attrs.frozen
class _PortMeta:
    """What a field factory records; completed into a :class:`Port` once the name is known."""

    causality: Causality
    type: VarType
    variability: Variability | None
    unit: str
    start: Any
    description: str
    shape: tuple[int, ...] | Callable[[Any], Sequence[int]]
    min: float | None
    max: float | None
    depends_on: tuple[str, ...] | None

    def port(self, name: str, instance: Any | None = None, value: Any = None) -> Port:
        shape = self.shape
        if callable(shape):
            shape = shape(instance) if instance is not None else ()
        start = self.start if value is None else value
        if isinstance(start, np.ndarray):
            start = start.copy()
        return Port(
            name=name,
            causality=self.causality,
            type=self.type,
            variability=self.variability,
            unit=self.unit,
            start=start,
            description=self.description,
            shape=shape,
            min=self.min,
            max=self.max,
            depends_on=self.depends_on,
        )


def _infer_type(start: Any, type_: VarType | str | None) -> VarType:
    if type_ is not None:
        return VarType(type_) if isinstance(type_, str) else type_
    if isinstance(start, bool):
        return VarType.BOOLEAN
    if isinstance(start, (int, np.integer)):
        return VarType.INTEGER
    if isinstance(start, str):
        return VarType.STRING
    return VarType.REAL


def _field(
    causality: Causality,
    start: Any,
    *,
    unit: str,
    description: str,
    type: VarType | str | None,
    variability: Variability | None,
    shape: Sequence[int] | Callable[[Any], Sequence[int]],
    min: float | None,
    max: float | None,
    depends_on: Sequence[str] | None,
    validator: Any,
    init: bool,
    converter: Any = None,
) -> Any:
    vtype = _infer_type(start, type)
    meta = _PortMeta(
        causality=causality,
        type=vtype,
        variability=variability,
        unit=unit,
        start=start,
        description=description,
        shape=shape if callable(shape) else tuple(shape),
        min=min,
        max=max,
        depends_on=None if depends_on is None else tuple(depends_on),
    )
    if callable(shape) or shape:
        def make(self: Any, _start: Any = start, _shape: Any = shape) -> np.ndarray:
            shp = _shape(self) if callable(_shape) else _shape
            return np.array(np.broadcast_to(np.asarray(_start, dtype=float), tuple(shp)))

        default: Any = attrs.Factory(make, takes_self=True)
    else:
        default = start
    # No on_setattr hooks: attrs would then route *every* attribute assignment of the
    # class through a Python-level __setattr__, which the step loop cannot afford.
    # Parameters are validated on construction, by Component.set, and again in setup.
    return attrs.field(
        default=default,
        validator=validator,
        converter=converter,
        init=init,
        metadata={PORT_KEY: meta},
        kw_only=True,
    )


def parameter(
    default: Any,
    *,
    unit: str = "",
    description: str = "",
    type: VarType | str | None = None,
    variability: Variability = Variability.FIXED,
    shape: Sequence[int] | Callable[[Any], Sequence[int]] = (),
    min: float | None = None,
    max: float | None = None,
    validator: Any = None,
    converter: Any = None,
) -> Any:
    """A parameter: a constructor argument, validated on construction and on assignment."""
    return _field(
        Causality.PARAMETER, default, unit=unit, description=description, type=type,
        variability=variability, shape=shape, min=min, max=max, depends_on=None,
        validator=validator, init=True, converter=converter,
    )


def input_port(
    start: Any = 0.0,
    *,
    unit: str = "",
    description: str = "",
    type: VarType | str | None = None,
    shape: Sequence[int] | Callable[[Any], Sequence[int]] = (),
    min: float | None = None,
    max: float | None = None,
) -> Any:
    """An input; holds its start value until something drives it."""
    return _field(
        Causality.INPUT, start, unit=unit, description=description, type=type, variability=None,
        shape=shape, min=min, max=max, depends_on=None, validator=None, init=False,
    )


def output_port(
    start: Any = 0.0,
    *,
    unit: str = "",
    description: str = "",
    type: VarType | str | None = None,
    shape: Sequence[int] | Callable[[Any], Sequence[int]] = (),
    depends_on: Sequence[str] = (),
    min: float | None = None,
    max: float | None = None,
) -> Any:
    """An output.  ``depends_on`` names the inputs it depends on directly; ``()`` is a state."""
    return _field(
        Causality.OUTPUT, start, unit=unit, description=description, type=type, variability=None,
        shape=shape, min=min, max=max, depends_on=depends_on, validator=None, init=False,
    )


def local_port(
    start: Any = 0.0,
    *,
    unit: str = "",
    description: str = "",
    type: VarType | str | None = None,
    shape: Sequence[int] | Callable[[Any], Sequence[int]] = (),
) -> Any:
    """A local variable: recordable, not connectable."""
    return _field(
        Causality.LOCAL, start, unit=unit, description=description, type=type, variability=None,
        shape=shape, min=None, max=None, depends_on=None, validator=None, init=False,
    )
