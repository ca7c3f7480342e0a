"""Port declarations, parameter validation and the component value-access contract."""

import numpy as np
import pytest

from components.oscillator import Mass, SpringDamper
from cosim import Causality, Component, VarType, component, input_port, output_port, parameter
from cosim.ports import Port, in_range, positive


@component
class Arr(Component):
    n: int = parameter(3, unit="1", description="array length", validator=positive)
    gain: float = parameter(2.0, unit="1", validator=in_range(0.0, 10.0))
    u: np.ndarray = input_port(0.0, unit="N", shape=lambda self: (self.n,))
    y: np.ndarray = output_port(1.5, unit="N", shape=lambda self: (self.n,), depends_on=("u",))
    flag: bool = output_port(False, description="any positive")
    count: int = output_port(0)

    def evaluate(self) -> None:
        self.y[...] = self.gain * self.u
        self.flag = bool(np.any(self.u > 0))

    def do_step(self, t: float, h: float) -> None:
        self.count += 1


def test_port_records_from_fields():
    ports = SpringDamper().ports
    assert list(ports) == ["k", "c", "x_a", "x_b", "v_a", "v_b", "F_a", "F_b", "E_spring"]
    k = ports["k"]
    assert (k.causality, k.type, k.unit, k.start) == (Causality.PARAMETER, VarType.REAL, "N/m", 1.0)
    assert ports["F_a"].depends_on == ("x_a", "x_b", "v_a", "v_b")
    assert ports["E_spring"].depends_on == ("x_a", "x_b")
    assert Mass().ports["x"].is_state_output


def test_types_inferred_and_array_shape_follows_parameter():
    c = Arr(n=4)
    ports = c.ports
    assert ports["flag"].type is VarType.BOOLEAN
    assert ports["count"].type is VarType.INTEGER
    assert ports["u"].shape == (4,) and ports["y"].size == 4
    assert ports["y"].flat_names() == ["y[0]", "y[1]", "y[2]", "y[3]"]
    c.set("n", 6)
    c.setup(0.0)
    assert c.get("u").shape == (6,)
    np.testing.assert_array_equal(c.get("y"), np.full(6, 1.5))


def test_only_real_ports_may_be_arrays():
    with pytest.raises(ValueError, match="only Real"):
        Port(name="b", causality=Causality.OUTPUT, type=VarType.BOOLEAN, shape=(2,))


@pytest.mark.parametrize("value", [-1.0, 0.0, float("nan"), float("inf")])
def test_positive_validator_names_component_parameter_value_and_range(value):
    with pytest.raises(ValueError) as info:
        Mass(m=value)
    msg = str(info.value)
    assert "Mass" in msg and "'m'" in msg and "kg" in msg and "> 0" in msg


def test_parameter_set_validates_and_setup_catches_direct_assignment():
    c = Arr()
    with pytest.raises(ValueError, match=r"gain.*\[0, 10\]"):
        c.set("gain", 11.0)
    c.gain = 12.0  # bypasses set(); setup re-validates before any work
    with pytest.raises(ValueError, match="gain"):
        c.setup(0.0)


def test_get_set_contract_and_copies():
    c = Arr()
    c.setup(0.0)
    c.set("u", [1.0, -2.0, 3.0])
    c.evaluate()
    y = c.get("y")
    np.testing.assert_array_equal(y, [2.0, -4.0, 6.0])
    y[0] = 99.0  # a copy: the component's output is untouched
    assert c.get("y")[0] == 2.0
    assert c.get("flag") is True
    with pytest.raises(ValueError, match=r"expected shape \(3,\)"):
        c.set("u", [1.0, 2.0])
    with pytest.raises(KeyError, match="did you mean"):
        c.set("uu", 1.0)
    with pytest.raises(KeyError, match="output"):
        c.set("y", [0, 0, 0])


def test_state_roundtrip():
    m = Mass(m=2.0, x0=1.0)
    m.setup(0.0)
    m.set("F", 4.0)
    m.do_step(0.0, 0.1)
    saved = m.get_state()
    x1 = m.get("x")
    m.do_step(0.1, 0.1)
    assert m.get("x") != x1
    m.set_state(saved)
    assert m.get("x") == x1
    m.do_step(0.1, 0.1)
    m2 = Mass(m=2.0, x0=1.0)
    m2.setup(0.0)
    m2.set("F", 4.0)
    m2.do_step(0.0, 0.1)
    m2.do_step(0.1, 0.1)
    assert m.get("x") == m2.get("x")


def _shipped_components():
    import importlib
    import inspect
    import pkgutil

    import components

    found = {}
    for mod in pkgutil.iter_modules(components.__path__):
        module = importlib.import_module(f"components.{mod.name}")
        for name, obj in vars(module).items():
            if inspect.isclass(obj) and issubclass(obj, Component) and obj.__module__ == module.__name__:
                found[f"{mod.name}.{name}"] = obj
    return found


@pytest.mark.parametrize("name", sorted(_shipped_components()))
def test_every_shipped_port_has_a_unit_and_a_description(name):
    comp = _shipped_components()[name]()
    for pname, port in comp.ports.items():
        assert port.description, f"{name}.{pname} has no description"
        if port.type is VarType.REAL:
            assert port.unit, f"{name}.{pname} has no unit"


@pytest.mark.parametrize("value", ["abc", [1.0, 2.0]])
def test_non_numbers_and_arrays_for_a_scalar_parameter_are_parameter_errors(value):
    from cosim import ParameterError

    c = Arr()
    with pytest.raises(ParameterError) as info:
        c.set("gain", value)
    msg = str(info.value)
    assert "Arr" in msg and "'gain'" in msg and repr(value) in msg
    with pytest.raises(ParameterError, match="'m'"):
        Mass(m=value)
    # an array parameter still takes arrays
    from components.pile import Pile

    Pile().set("gauge_depths", np.array([2.0, 3.0, 4.0]))


def test_boolean_parameter_rejects_strings():
    from components.testing_parts import DashpotPile
    from cosim import ParameterError

    p = DashpotPile()
    # one rule: true/false/1/0/yes/no (any case) mean what they say; bool() of anything else
    # (a non-empty string is truthy) would switch the option on silently
    with pytest.raises(ParameterError, match=r"DashpotPile: parameter 'settle' = 'maybe' .*True or False"):
        p.set("settle", "maybe")
    for text, value in (("false", False), ("No", False), ("0", False), ("TRUE", True), ("yes", True)):
        p.set("settle", text)
        assert p.settle is value
    p.set("settle", False)
    assert p.settle is False
