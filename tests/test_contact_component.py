"""The contact component in runs: ports, wiring checks, two-mass impact, momentum and energy with the Pile."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from components.contact import Contact, pile_connections
from components.pile import Pile
from cosim import System
from cosim.errors import WiringError
from cosim.ports import Causality
from tests.contact_parts import RigidPile, RigidSleeve


def test_ports_have_units_descriptions_and_feedthrough() -> None:
    c = Contact()
    for name, p in c.ports.items():
        assert p.description, name
        if p.type.value == "Real" and p.causality is not Causality.PARAMETER:
            assert p.unit, name
    for name in ("q_pile_x", "q_pile_y", "F_sleeve", "M_sleeve"):
        deps = set(c.ports[name].depends_on)
        assert {"u_pile_x", "u_pile_y", "u_sleeve", "rot_sleeve"} <= deps
    assert c.ports["u_pile_x"].shape == (4,)


def test_for_pile_matches_the_pile_and_a_forced_mismatch_names_both_ports() -> None:
    pile = Pile(penetration=43.3, dz=0.25)
    good = Contact.for_pile(pile)
    assert good.ports["u_pile_x"].shape == pile.ports["u_sleeve_x"].shape == (6,)
    s = System()
    s.add("pile", pile)
    s.add("contact", Contact.for_pile(pile, dz=0.5, penetration=40.0))  # forced: 4 nodes against 6
    for src, dst in pile_connections(template=None):
        s.connect(src, dst)
    with pytest.raises(WiringError) as err:
        s.validate()
    msg = str(err.value)
    assert "contact.u_pile_x" in msg and "pile.u_sleeve_x" in msg
    assert "pile.q_sleeve_x" in msg and "contact.q_pile_x" in msg


def _two_mass(mode: str, gap: float, h: float, stop: float, m1: float, m2: float, K: float, v: float):
    s = System()
    s.add("p", RigidPile(n=4, m=m1, v0_x=v))
    s.add("c", Contact(K=K, mode=mode, clearance=gap))
    s.add("s", RigidSleeve(m=m2, J=1e3))
    for src, dst in pile_connections("p", "c", "s"):
        s.connect(src, dst)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return s.run(stop, h, record=["c.F_interaction", "c.F_sleeve", "c.q_pile_x", "s.impulse", "s.angular_impulse",
                                        "c.M_sleeve", "c.W_pile", "c.W_sleeve", "c.E_spring"], progress=False)


@pytest.mark.parametrize("mode, gap", [("radial", 5e-3), ("one_sided", 0.0)])
def test_two_mass_impact_is_the_closed_form_half_sine(mode: str, gap: float) -> None:
    m1, m2, K, v = 2000.0, 3000.0, 2.1e9, 0.5
    mu = m1 * m2 / (m1 + m2)
    T, F = math.pi * math.sqrt(mu / K), v * math.sqrt(K * mu)
    h = T / 2000
    # stop before a radial contact could reach the opposite wall (2 g / v after separation)
    r = _two_mass(mode, gap, h, h * round((1.5 * T + gap / v) / h), m1, m2, K, v)
    f = r["c.F_interaction"]
    on = np.nonzero(f > 0)[0]
    assert np.all(np.diff(on) == 1)  # one contact
    duration = on.size * h  # samples with force: duration within one step
    assert abs(duration - T) <= 1.01 * h
    assert abs(f.max() - F) / F < 2e-5
    # the rigid pile's impulse is its momentum change: contact ends with the elastic-impact velocities
    imp = r["s.impulse"][-1, 0]
    assert imp == pytest.approx(2 * mu * v, rel=1e-4)
    # energy: no loss in the contact (work on both bodies = - stored energy change)
    W = r["c.W_pile"] + r["c.W_sleeve"]
    assert np.max(np.abs(W + r["c.E_spring"])) < 1e-3 * 0.5 * mu * v**2


PILE = dict(shaft_damping=False, tip=False, static_init=True, pile_length=30.0, follower_length=0.0, penetration=20.0)


def _pile_sleeve(mode: str, gap: float, stop: float = 0.01, h: float = 5e-5):
    pile = Pile(**PILE)
    s = System()
    s.add("pile", pile)
    s.add("contact", Contact.for_pile(pile, K=2.1e9, mode=mode, clearance=gap))
    s.add("sleeve", RigidSleeve(m=2000.0, J=800.0, v0=np.array([0.2, -0.1, 0.0])))
    for src, dst in pile_connections(template="sleeve"):
        s.connect(src, dst)
    rec = ["pile.E_kin_lateral", "pile.E_strain_lateral", "pile.W_sleeve", "pile.W_ext_lateral", "sleeve.E_kin",
           "sleeve.impulse", "sleeve.angular_impulse", "sleeve.u_sleeve", "sleeve.rot_sleeve", "pile.u_sleeve_x",
           "pile.u_sleeve_y", "contact.*"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return s.run(stop, h, record=rec, progress=False), h


@pytest.fixture(scope="module")
def linear_run():
    return _pile_sleeve("radial", 0.0)


def test_momentum_passes_without_loss(linear_run) -> None:
    r, h = linear_run
    q = np.stack([r["contact.q_pile_x"].sum(1), r["contact.q_pile_y"].sum(1), r["contact.q_pile_z"].sum(1)], 1)
    I_pile = h * np.cumsum(q[:-1], 0)
    I_sleeve = r["sleeve.impulse"][1:]
    scale = np.abs(I_sleeve).max()
    assert scale > 10.0  # something happened
    np.testing.assert_allclose(I_pile, -I_sleeve, rtol=0, atol=1e-12 * scale)
    d = r["contact.d_nodes"][0]
    Mp = np.stack([-(r["contact.q_pile_y"] @ d), r["contact.q_pile_x"] @ d], 1)  # moment on the pile about the ref point
    np.testing.assert_allclose(h * np.cumsum(Mp[:-1], 0), -r["sleeve.angular_impulse"][1:, :2], rtol=0,
                               atol=1e-12 * np.abs(r["sleeve.angular_impulse"]).max())


def test_energy_closes_with_damping_off(linear_run) -> None:
    """Pile + contact + sleeve: the discrete energy of the central-difference scheme is conserved.

    The pile reports energy at t_n - h/2 (kinetic from v_{n-1/2}, strain 1/2 u_{n-1} K u_n); the
    matching spring energy of the linear contact is -1/2 f_{n-1} . y_n (f the generalised
    contact forces, y the displacements), computed here from the contact's own outputs.
    """
    r, h = linear_run
    E0 = 0.5 * 2000.0 * (0.2**2 + 0.1**2)
    f = np.concatenate([r["contact.q_pile_x"], r["contact.q_pile_y"], r["contact.F_sleeve"], r["contact.M_sleeve"]], 1)
    y = np.concatenate([r["pile.u_sleeve_x"], r["pile.u_sleeve_y"], r["sleeve.u_sleeve"], r["sleeve.rot_sleeve"]], 1)
    E_spring_half = -0.5 * np.sum(f[:-1] * y[1:], 1)
    E = r["pile.E_kin_lateral"][1:] + r["pile.E_strain_lateral"][1:] + r["sleeve.E_kin"][1:] + E_spring_half
    assert np.max(r["contact.E_spring"]) > 0.01 * E0  # the springs carried a good part of it
    assert np.max(np.abs(E - E0)) < 1e-6 * E0
    # the contact's own bookkeeping: work on pile + sleeve = - stored energy change (linear case: exact)
    W = r["contact.W_pile"] + r["contact.W_sleeve"]
    np.testing.assert_allclose(W, -(r["contact.E_spring"] - r["contact.E_spring"][0]), rtol=0, atol=1e-9 * E0)



def test_energy_with_clearance_converges_at_second_order() -> None:
    """Opening and closing springs: the discrete energy (spring energy averaged to t_n - h/2, where
    pile and sleeve report theirs) closes to O(h^2); fitted over four steps."""
    E0 = 0.5 * 2000.0 * (0.2**2 + 0.1**2)
    hs = np.array([5e-5, 2.5e-5, 1.25e-5, 6.25e-6])
    err = []
    for h in hs:
        r, _ = _pile_sleeve("radial", 1e-4, stop=0.01, h=float(h))
        c = r["contact.in_contact"]
        assert 0.2 < c.mean() < 0.9  # the springs open and close
        U = r["contact.E_spring"]
        E = r["pile.E_kin_lateral"][1:] + r["pile.E_strain_lateral"][1:] + r["sleeve.E_kin"][1:] + 0.5 * (U[1:] + U[:-1])
        err.append(np.max(np.abs(E - E0)) / E0)
    rate = np.polyfit(np.log(hs), np.log(err), 1)[0]
    assert rate > 1.8
    assert err[-1] < 2e-5


# ----------------------------------------------------------------------------- step-loop paths
_OUTPUTS = ("q_pile_x", "q_pile_y", "q_pile_z", "F_sleeve", "M_sleeve", "in_contact", "f_segment", "F_interaction",
            "E_spring", "W_pile", "W_sleeve")


def _drive(c: Contact, steps: int = 40, seed: int = 3) -> np.ndarray:
    """Outputs after every call of a master-like sequence: inputs changed in two batches with
    an evaluate after each (as the master's propagation does), a repeated evaluate, a step."""
    rng = np.random.default_rng(seed)
    n = c.ports["u_pile_x"].shape[0]
    rows = []

    def out() -> None:
        rows.append(np.concatenate([np.ravel(c.get(name)) for name in _OUTPUTS]))

    for _ in range(steps):
        c.set("u_pile_x", 1e-3 * rng.normal(size=n))
        c.set("v_pile_z", 0.05 * rng.normal(size=n))
        c.evaluate()
        out()
        c.set("u_pile_y", 1e-3 * rng.normal(size=n))
        c.set("w_pile", 1e-3 * rng.normal(size=n))
        for name in ("u_sleeve", "rot_sleeve", "v_sleeve"):
            c.set(name, 5e-4 * rng.normal(size=3))
        c.evaluate()
        c.evaluate()
        out()
        c.do_step(0.0, 1e-4)
        out()
    return np.array(rows)


@pytest.mark.parametrize("params", [
    {"clearance": 8e-4},
    {"clearance": 0.0, "u_sleeve_ref": np.array([2e-4, -1e-4, 0.0]), "rot_sleeve_ref": np.array([1e-4, 3e-4, 0.0])},
    {"mode": "one_sided", "azimuth": 30.0, "clearance": 2e-4},
    {"clearance": 3e-4, "friction": 0.3, "friction_velocity": 1e-2, "dz": 0.25},
])
def test_compiled_step_loop_matches_the_numpy_path(params: dict) -> None:
    # the one-call kernel (compiled when numba is installed) against the law's matrix form
    runs = []
    for compiled in (True, False):
        c = Contact(**params)
        c.kernel = compiled
        c.setup()
        c.initialise()
        runs.append(_drive(c))
    a, b = runs
    n = Contact(**params).ports["u_pile_x"].shape[0]
    closed = a[:, 3 * n + 6:4 * n + 6]  # in_contact
    assert closed.max() == 1.0 and (closed.min() == 0.0 or params.get("clearance") == 0.0)
    assert (np.abs(a[:, 2 * n:3 * n]).max() > 0.0) == ("friction" in params)  # q_pile_z
    scale = np.max(np.abs(a), axis=0)
    scale[scale == 0] = 1.0
    assert np.max(np.abs(a - b) / scale) <= 1e-12


@pytest.mark.parametrize("compiled", [True, False])
def test_state_restore_is_exact(compiled: bool) -> None:
    c = Contact(clearance=3e-4, friction=0.3, friction_velocity=1e-2)
    c.kernel = compiled
    c.setup()
    c.initialise()
    _drive(c, 5, seed=1)
    saved = c.get_state()
    first = _drive(c, 5, seed=2)
    c.set_state(saved)
    again = _drive(c, 5, seed=2)
    assert np.array_equal(first, again)
