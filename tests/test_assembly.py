"""Assembly: parts stepped as one component reproduce the same parts co-simulated."""

import numpy as np
import pytest

from components.oscillator import Mass, SpringDamper
from cosim import Causality, System, WiringError
from cosim.assembly import Assembly
from scenarios.two_mass import build


class Oscillator(Assembly):
    def __init__(self):
        super().__init__(
            {"a": Mass(m=1.0, x0=0.1), "spring": SpringDamper(k=100.0, c=0.3), "b": Mass(m=2.0)},
            internal=["a.F", "b.F", "spring.x_a", "spring.x_b", "spring.v_a", "spring.v_b"],
        )

    def couple(self):
        a, s, b = self.parts["a"], self.parts["spring"], self.parts["b"]
        s.x_a, s.v_a, s.x_b, s.v_b = a.x, a.v, b.x, b.v
        s.evaluate()
        a.F, b.F = s.F_a, s.F_b


def test_assembly_matches_cosimulation_bit_for_bit():
    co = build(c=0.3).run(2.0, 1e-3, record=["a.x", "b.v", "spring.F_a"])
    s = System()
    s.add("osc", Oscillator())
    mono = s.run(2.0, 1e-3, record=["osc.a.x", "osc.b.v", "osc.spring.F_a"])
    for name in ("a.x", "b.v", "spring.F_a"):
        np.testing.assert_array_equal(mono[f"osc.{name}"], co[name])


def test_internal_ports_are_locals_and_cannot_be_wired():
    osc = Oscillator()
    ports = osc.ports
    assert ports["a.F"].causality is Causality.LOCAL
    assert ports["spring.F_a"].causality is Causality.OUTPUT and ports["spring.F_a"].depends_on == ()
    assert osc.parameters["spring.k"] == 100.0
    s = System()
    s.add("osc", osc)
    s.add("m", Mass())
    s.connect("m.x", "osc.spring.x_a")
    with pytest.raises(WiringError, match="osc.spring.x_a: is a local"):
        s.validate()
    with pytest.raises(KeyError, match="does not exist"):
        Assembly({"a": Mass()}, internal=["a.G"])


class DrivenOscillator(Assembly):
    """The oscillator with end A's position and velocity driven from outside (spring.x_a, v_a)."""

    def __init__(self):
        super().__init__(
            {"spring": SpringDamper(k=100.0, c=0.3), "b": Mass(m=2.0)},
            internal=["b.F", "spring.x_b", "spring.v_b"],
        )

    def couple(self):
        s, b = self.parts["spring"], self.parts["b"]
        s.x_b, s.v_b = b.x, b.v
        s.evaluate()
        b.F = s.F_b


def test_assembly_output_fed_through_from_an_outside_input_is_not_a_stale_state():
    osc = DrivenOscillator()
    assert osc.ports["spring.F_a"].depends_on == ("spring.x_a", "spring.v_a")
    assert osc.ports["b.x"].depends_on == ()
    co = build(c=0.3).run(1.0, 1e-3, record=["a.x", "b.x", "spring.F_a"])
    s = System()
    s.add("a", Mass(m=1.0, x0=0.1))
    s.add("osc", DrivenOscillator())
    s.connect("a.x", "osc.spring.x_a")
    s.connect("a.v", "osc.spring.v_a")
    s.connect("osc.spring.F_a", "a.F")
    mono = s.run(1.0, 1e-3, record=["a.x", "osc.b.x", "osc.spring.F_a"])
    np.testing.assert_array_equal(mono["a.x"], co["a.x"])
    np.testing.assert_array_equal(mono["osc.b.x"], co["b.x"])
    np.testing.assert_array_equal(mono["osc.spring.F_a"], co["spring.F_a"])
