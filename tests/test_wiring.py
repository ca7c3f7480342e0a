"""Wiring checks: one WiringError listing every problem as component.port with a fix."""


import numpy as np
import pytest

from components.oscillator import Mass, SpringDamper
from cosim import Component, System, WiringError, component, input_port, output_port, parameter
from cosim.system import UnconnectedInputWarning


@component
class Vec(Component):
    u: np.ndarray = input_port(0.0, unit="N", shape=(3,))
    y: np.ndarray = output_port(0.0, unit="m", shape=(3,))
    n: int = output_port(0)
    s: float = input_port(0.0, unit="m")
    p: float = parameter(1.0, unit="kg")

    def do_step(self, t, h):
        pass


@component
class Gain(Component):
    """Direct feedthrough y = 2u."""

    u: float = input_port(0.0, unit="m")
    y: float = output_port(0.0, unit="m", depends_on=("u",))

    def evaluate(self):
        self.y = 2 * self.u

    def do_step(self, t, h):
        pass


def problems(system: System) -> list[str]:
    with pytest.raises(WiringError) as info:
        system.validate()
    return info.value.problems


def test_all_problems_reported_at_once():
    s = System()
    s.add("a", Mass())
    s.add("a", Mass())  # duplicate
    s.add("spring", SpringDamper())
    s.add("v", Vec())
    s.connect("aa.x", "spring.x_a")  # unknown component
    s.connect("a.xx", "spring.x_b")  # unknown port
    s.connect("spring.x_a", "a.F")  # input as source
    s.connect("a.x", "a.v")  # output as target
    s.connect("v.n", "spring.v_a")  # Integer -> Real
    s.connect("v.y", "a.F")  # shape
    s.connect("a.x", "v.u[1]")  # unit m -> N
    s.connect("spring.F_a", "v.u[5]")  # index out of range
    s.connect("spring.F_b", "a.F[0]")  # indexing a scalar
    s.connect("spring.F_a", "a.F")  # a.F now driven twice (with the shape error above)
    probs = problems(s)
    text = "\n".join(probs)
    assert "a: a component of that name was already added" in text
    assert "aa.x: no component 'aa'; did you mean 'a'" in text
    assert "a.xx: a has no port 'xx'; did you mean 'x'" in text
    assert "spring.x_a: is an input, a connection must start at an output" in text
    assert "a.v: is an output, a connection must end at an input" in text
    assert "spring.v_a: type Real cannot take v.n of type Integer" in text
    assert "a.F: shape scalar does not match v.y of shape (3,)" in text
    assert "v.u[1]: unit 'N' does not match a.x in 'm'" in text
    assert "v.u[5]: index 5 out of range" in text
    assert "a.F[0]: F is a scalar and cannot be indexed" in text
    assert "a.F: unit 'N' does not match v.y in 'm'" in text
    assert "a.F: driven more than once" in text
    assert len(probs) == 12


def test_swapped_ends_get_a_hint():
    s = System()
    s.add("a", Mass())
    s.add("spring", SpringDamper())
    s.connect("a.F", "spring.F_a")
    assert any("look swapped" in p for p in problems(s))


def test_algebraic_loop_names_the_cycle():
    s = System()
    s.add("g1", Gain())
    s.add("g2", Gain())
    s.connect("g1.y", "g2.u")
    s.connect("g2.y", "g1.u")
    (p,) = problems(s)
    assert "algebraic loop" in p
    assert "g1.y" in p and "g2.u" in p and "g2.y" in p and "g1.u" in p


def test_component_cycle_through_state_is_not_a_loop():
    s = System()
    s.add("m", Mass())
    s.add("g", Gain())
    s.connect("m.x", "g.u")
    s.add("spring", SpringDamper())
    s.connect("g.y", "spring.x_a")
    s.connect("spring.F_a", "m.F")
    notes = s.validate()
    assert any("spring.x_b" in n for n in notes)


def test_bad_names_and_rate():
    s = System()
    s.add("bad name", Mass())
    s.add("m", Mass(), rate=0)
    s.add("q", Mass(), extrapolation="cubic")
    text = "\n".join(problems(s))
    assert "'bad name': component names must be identifiers" in text and "bad_name" in text
    assert "rate=0 must be a whole number >= 1" in text
    assert "extrapolation='cubic'" in text


def test_element_wise_array_connections_and_unconnected_warning():
    s = System()
    s.add("v", Vec())
    s.add("w", Vec())
    s.add("m", Mass())
    s.connect("v.y[2]", "w.s")
    notes = s.validate()
    assert "w.u" in notes[0] and "v.s" in notes[0] and "m.F" in notes[0]
    assert s.graph.edges["v", "w"]["connections"] == [("y[2]", "s")]


def test_partially_driven_array_is_listed():
    s = System()
    s.add("m", Mass())
    s.add("v", Vec())
    s.add("spring", SpringDamper())
    s.connect("spring.F_a", "v.u[1]")
    notes = s.validate()
    assert "v.u (2 of 3 elements)" in notes[0]


def test_run_warns_about_unconnected_inputs():
    s = System()
    s.add("m", Mass())
    with pytest.warns(UnconnectedInputWarning, match="m.F"):
        s.run(0.01, 0.001)


def test_graph_edges_carry_port_pairs():
    s = System()
    s.add("a", Mass())
    s.add("spring", SpringDamper())
    s.connect("a.x", "spring.x_a")
    s.connect("a.v", "spring.v_a")
    s.connect("spring.F_a", "a.F")
    assert s.graph.edges["a", "spring"]["connections"] == [("x", "x_a"), ("v", "v_a")]
    assert s.graph.edges["spring", "a"]["connections"] == [("F_a", "F")]
    assert s.graph.nodes["a"]["component"] is s["a"]


def test_loop_is_listed_together_with_other_problems():
    s = System()
    s.add("g1", Gain())
    s.add("g2", Gain())
    s.connect("g1.y", "g2.u")
    s.connect("g2.y", "g1.u")
    s.connect("g3.y", "g1.u")  # unknown component, and g1.u would be driven twice
    probs = problems(s)
    assert any("algebraic loop" in p for p in probs)
    assert any("no component 'g3'" in p for p in probs)


@component
class TypoGain(Component):
    """depends_on misspells its input: the plan would evaluate it before u is set."""

    u: float = input_port(0.0, unit="m")
    y: float = output_port(0.0, unit="m", depends_on=("U",))
    z: float = output_port(0.0, unit="m", depends_on=("p",))
    p: float = parameter(1.0, unit="m")

    def evaluate(self):
        self.y = 2 * self.u

    def do_step(self, t, h):
        pass


def test_depends_on_must_name_inputs_of_the_component():
    s = System()
    s.add("g", TypoGain())
    s.add("m", Mass())
    s.connect("m.x", "g.u")
    probs = problems(s)
    text = "\n".join(probs)
    assert "g.y: depends_on names 'U', which is not an input of g; known: u" in text
    assert "g.z: depends_on names 'p', which is not an input of g" in text
    assert len(probs) == 2


def test_one_instance_added_under_two_names_is_a_problem():
    s = System()
    m = Mass()
    s.add("a", m)
    s.add("b", m)  # would be set up twice and stepped twice per macro step
    (p,) = problems(s)
    assert "b: this Mass instance was already added as 'a'" in p


def test_connections_made_before_add_are_on_the_graph():
    s = System()
    s.connect("a.x", "spring.x_a")
    s.connect("spring.F_a", "a.F")
    s.add("a", Mass())
    s.add("spring", SpringDamper())
    assert s.graph.edges["a", "spring"]["connections"] == [("x", "x_a")]
    assert s.graph.edges["spring", "a"]["connections"] == [("F_a", "F")]
    assert "a.x -> spring.x_a" in s.describe()


def test_inputs_left_free_on_purpose_give_no_warning_and_bad_declarations_are_listed():
    s = System("free")
    s.add("v", Vec())
    s.add("g", Gain())
    s.leave_free("v.u", reason="nothing drives it in this scenario")
    assert s.validate() == ["unconnected inputs keep their start values: v.s, g.u"]
    s.leave_free("v.s", "g.u")
    assert s.validate() == []
    r = s.run(0.02, 0.01, record=[])
    assert r.metadata["free_inputs"] == {"v.u": "nothing drives it in this scenario", "v.s": "", "g.u": ""}

    bad = System("bad")
    bad.add("v", Vec())
    bad.add("g", Gain())
    bad.connect("v.n", "g.u")  # type mismatch aside, g.u is driven
    bad.leave_free("w.u", "v.y", "g.u")
    found = problems(bad)
    assert any(p.startswith("'w.u': leave_free names no component 'w'") for p in found), found
    assert any(p.startswith("v.y: leave_free names no input of v") for p in found), found
    assert "g.u: declared free (leave_free) but driven by v.n; drop one of the two" in found
