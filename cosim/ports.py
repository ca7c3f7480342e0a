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
    "Range",
    "declared_range",
    "coerce",
    "BOOL_WORDS",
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


# --------------------------------------------------------------------------- coercion
#: the strings a Boolean parameter accepts (case-insensitive), and what they mean
BOOL_WORDS = {"true": True, "false": False, "1": True, "0": False, "yes": True, "no": False}


class _NotCoercible(Exception):
    """Internal: ``value`` has no meaning as the declared type; ``valid`` says what would."""

    def __init__(self, valid: str):
        super().__init__(valid)
        self.valid = valid


def coerce(value: Any, vtype: VarType, shape: tuple[int, ...] | None = ()) -> Any:
    """``value`` as the declared type and shape, by one rule for every parameter.

    * Real: a real number (not a bool) or a string that parses as one (``"24e3"``);
    * Integer: a whole number, or a string of one (``"3"``, ``"3.0"``);
    * Boolean: ``True``/``False`` (also numpy's), ``0``/``1``, or one of the strings
      true/false/1/0/yes/no in any case; never ``bool()`` of anything else;
    * String: a string (or a path);
    * a Real array: anything numpy reads as floats of exactly ``shape`` (no broadcasting:
      a scalar for a shape-(3,) parameter is an error, not three copies).  ``shape=None``
      (a shape that depends on other parameters) checks only that it is an array.

    Raises ``_NotCoercible`` (turned into :class:`ParameterError` naming the owner by the
    callers).  Non-finite numbers pass here; ranges are the validators' business.
    """
    if shape is None or shape:
        if isinstance(value, (str, bytes, bool)) or value is None:
            raise _NotCoercible(f"an array of numbers of shape {shape or '(n,)'}")
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise _NotCoercible(f"an array of numbers of shape {shape or '(n,)'}") from None
        if (shape is None and arr.ndim == 0) or (shape and arr.shape != tuple(shape)):
            raise _NotCoercible(f"an array of numbers of shape {shape or '(n,)'} (got shape {arr.shape})")
        return arr
    if vtype is VarType.REAL:
        if isinstance(value, (bool, np.bool_)) or value is None:
            raise _NotCoercible("a real number")
        if isinstance(value, (int, float, np.integer, np.floating)):
            return float(value)
        if isinstance(value, str):
            try:
                return float(value.strip())
            except ValueError:
                raise _NotCoercible("a real number") from None
        if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
            return float(value)
        raise _NotCoercible("a real number (a scalar)")
    if vtype is VarType.INTEGER:
        if isinstance(value, (bool, np.bool_)) or value is None:
            raise _NotCoercible("a whole number")
        if isinstance(value, (int, np.integer)):
            return int(value)
        v = value
        if isinstance(v, str):
            try:
                v = float(v.strip())
            except ValueError:
                raise _NotCoercible("a whole number") from None
        if isinstance(v, (float, np.floating)) and math.isfinite(v) and float(v).is_integer():
            return int(v)
        raise _NotCoercible("a whole number")
    if vtype is VarType.BOOLEAN:
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        if isinstance(value, (int, np.integer)) and value in (0, 1):
            return bool(value)
        if isinstance(value, str) and value.strip().lower() in BOOL_WORDS:
            return BOOL_WORDS[value.strip().lower()]
        raise _NotCoercible("True or False (or one of true/false/1/0/yes/no)")
    if vtype is VarType.STRING:
        if isinstance(value, str):
            return value
        if hasattr(value, "__fspath__"):
            return str(value.__fspath__())
        raise _NotCoercible("a string")
    raise _NotCoercible(vtype.value)  # pragma: no cover - every VarType handled above


def _soft_converter(vtype: VarType, shape: Any) -> Callable[[Any], Any]:
    """attrs converter: the coerced value where the rule gives one, else the value unchanged
    (the field's validator then raises, naming the component and parameter)."""
    static = None if callable(shape) else tuple(shape)

    def convert(value: Any) -> Any:
        try:
            return coerce(value, vtype, static)
        except _NotCoercible:
            return value

    return convert


def _typed(meta: "_PortMeta", user: Any) -> Callable:
    """attrs validator: the value has the declared type and shape (coercing one assigned
    directly after construction, so ``setup`` sees the same value the constructor would
    have stored), lies in ``[min, max]`` where declared, then passes ``user``."""

    def check(instance: Any, attribute: attrs.Attribute, value: Any) -> None:
        shape = meta.shape(instance) if callable(meta.shape) else meta.shape
        try:
            coerced = coerce(value, meta.type, tuple(shape) if shape is not None else None)
        except _NotCoercible as exc:
            raise ParameterError(_bad(instance, attribute, value, exc.valid)) from None
        if coerced is not value and not (isinstance(value, np.ndarray) and coerced.dtype == value.dtype
                                          and np.array_equal(coerced, value, equal_nan=True)):
            object.__setattr__(instance, attribute.name, coerced)
        if meta.type in (VarType.REAL, VarType.INTEGER) and (meta.min is not None or meta.max is not None):
            Range(-math.inf if meta.min is None else meta.min,
                  math.inf if meta.max is None else meta.max)(instance, attribute, coerced)
        if user is not None:
            user(instance, attribute, coerced)

    if isinstance(user, (list, tuple)):
        checks = list(user)
        user = lambda i, a, v: [c(i, a, v) for c in checks]  # noqa: E731
        user.declared = checks  # type: ignore[attr-defined]
    check.declared = getattr(user, "declared", user)  # type: ignore[attr-defined]  # for declared_range()
    return check


# --------------------------------------------------------------------------- validators
@attrs.frozen
class Range:
    """attrs validator: every value finite and within ``low .. high`` (ends open or closed).

    The range a parameter declares, in one place: the validator checks it, the error
    message quotes it, :func:`declared_range` reads it back (for documentation and the
    property tests).
    """

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False

    @property
    def valid(self) -> str:
        if self.low == -math.inf and self.high == math.inf:
            return "a finite number"
        if self.high == math.inf:
            return f"a finite value {'>' if self.low_open else '>='} {self.low:g}"
        if self.low == -math.inf:
            return f"a finite value {'<' if self.high_open else '<='} {self.high:g}"
        lb = "(" if self.low_open else "["
        hb = ")" if self.high_open else "]"
        return (f"a value in {lb}{self.low:g}, {self.high:g}{hb}, i.e. {'>' if self.low_open else '>='} "
                f"{self.low:g} and {'<' if self.high_open else '<='} {self.high:g}")

    def contains(self, value: Any) -> bool:
        arr = np.asarray(value, dtype=float)
        ok = bool(np.all(np.isfinite(arr)))
        ok = ok and bool(np.all(arr > self.low if self.low_open else arr >= self.low))
        return ok and bool(np.all(arr < self.high if self.high_open else arr <= self.high))

    def __call__(self, instance: Any, attribute: attrs.Attribute, value: Any) -> None:
        arr = _numbers(instance, attribute, value, self.valid)
        if not self.contains(arr):
            raise ParameterError(_bad(instance, attribute, value, self.valid))


def _numbers(instance: Any, attribute: attrs.Attribute, value: Any, valid: str) -> np.ndarray:
    """``value`` as a float array; ParameterError for a non-number, or an array for a scalar port."""
    if isinstance(value, (str, bool, np.bool_)) or value is None:
        raise ParameterError(_bad(instance, attribute, value, valid))
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(_bad(instance, attribute, value, valid)) from None
    meta = attribute.metadata.get(PORT_KEY)
    if arr.ndim and meta is not None and meta.shape == ():
        raise ParameterError(_bad(instance, attribute, value, f"a scalar: {valid}"))
    return arr


#: attrs validator: strictly positive finite number (or array of them)
positive = Range(0.0, math.inf, low_open=True)
#: attrs validator: finite number >= 0 (or array of them)
non_negative = Range(0.0, math.inf)
#: attrs validator: finite number (or array of them)
finite = Range()


def in_range(low: float, high: float, *, low_open: bool = False, high_open: bool = False) -> Range:
    """attrs validator factory: ``low <= value <= high`` (ends open on request)."""
    return Range(float(low), float(high), low_open, high_open)


def declared_range(field: attrs.Attribute) -> Range | None:
    """The :class:`Range` a parameter field declares (its validator or its min/max), if any."""
    meta = field.metadata.get(PORT_KEY)
    v = getattr(field.validator, "declared", field.validator)
    if isinstance(v, Range):
        return v
    ranges = [r for r in v if isinstance(r, Range)] if isinstance(v, (list, tuple)) else []
    if ranges:  # several: their intersection
        low = max(ranges, key=lambda r: (r.low, r.low_open))
        high = min(ranges, key=lambda r: (r.high, not r.high_open))
        return Range(low.low, high.high, low.low_open, high.high_open)
    if meta is not None and (meta.min is not None or meta.max is not None):
        return Range(-math.inf if meta.min is None else meta.min, math.inf if meta.max is None else meta.max)
    return None


def _bad(instance: Any, attribute: attrs.Attribute, value: Any, valid: str) -> str:
    meta = attribute.metadata.get(PORT_KEY)
    unit = f" {meta.unit}" if meta is not None and meta.unit else ""
    owner = getattr(instance, "instance_name", None) or type(instance).__name__
    shown = value if not isinstance(value, np.ndarray) else value.tolist()
    return f"{owner}: parameter {attribute.name!r} = {shown!r}{unit} is invalid; expected {valid}"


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
    if causality is Causality.PARAMETER:
        # one coercion rule and the declared type/shape/range check for every parameter
        soft = _soft_converter(vtype, meta.shape if not callable(meta.shape) else meta.shape)
        user_conv = converter
        converter = soft if user_conv is None else (lambda v, _s=soft, _u=user_conv: _u(_s(v)))
        validator = _typed(meta, validator)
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
