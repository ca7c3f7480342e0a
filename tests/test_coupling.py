"""Coupling of a stiff spring split across components: the two-mass oscillator scenario.

(a) undamped, the split system converges to the closed form at second order in h;
(b) undamped, no energy drift over 10,000 periods at omega*h = 0.1;
(c) it matches the same equations integrated as one component to 1e-12, damped or not.
"""

import math

import numpy as np
import pytest

from scenarios.two_mass import SCENARIO, build, exact_positions

M_A, M_B, K = 1.0, 2.0, 100.0
OMEGA = math.sqrt(K * (1 / M_A + 1 / M_B))


def test_second_order_convergence_to_closed_form():
    errors = []
    steps = [0.01 / 2**i for i in range(4)]
    for h in steps:
        r = build(m_a=M_A, m_b=M_B, k=K).run(1.0, h, record=["a.x", "b.x"])
        xa, xb = exact_positions(r.time, M_A, M_B, K, 0.1)
        errors.append(max(np.max(np.abs(r["a.x"] - xa)), np.max(np.abs(r["b.x"] - xb))))
    orders = [math.log2(e0 / e1) for e0, e1 in zip(errors, errors[1:])]
    assert all(1.95 < p < 2.05 for p in orders), orders


def test_no_energy_drift_over_ten_thousand_periods():
    h = 0.1 / OMEGA
    period = 2 * math.pi / OMEGA
    n = round(10_000 * period / h)
    r = build(m_a=M_A, m_b=M_B, k=K).run(n * h, h, record=["a.x", "b.x"])
    xa, xb = r["a.x"], r["b.x"]
    # the scheme's own velocity at t_n is the central difference of positions
    va = (xa[2:] - xa[:-2]) / (2 * h)
    vb = (xb[2:] - xb[:-2]) / (2 * h)
    energy = 0.5 * M_A * va**2 + 0.5 * M_B * vb**2 + 0.5 * K * (xb[1:-1] - xa[1:-1]) ** 2
    e0 = 0.5 * K * 0.1**2
    per_100 = int(round(100 * period / h))
    drift = abs(energy[-per_100:].mean() / energy[:per_100].mean() - 1)
    assert drift < 1e-4, drift
    # leapfrog's energy oscillates by (omega h)^2/4 = 0.25 % about its start, never more
    assert np.max(np.abs(energy / e0 - 1)) < 0.005
    assert np.max(np.abs(energy / e0 - 1)) == pytest.approx((0.1**2) / 4, rel=0.02)


@pytest.mark.parametrize("c", [0.0, 0.8])
@pytest.mark.parametrize("scheme", ["jacobi"])
def test_split_matches_monolithic(c, scheme):
    h = 1e-3
    split = build(m_a=M_A, m_b=M_B, k=K, c=c).run(3.0, h, record=["a.x", "b.x", "a.v", "b.v"], scheme=scheme)
    mono = build(m_a=M_A, m_b=M_B, k=K, c=c, monolithic=True).run(3.0, h)
    for mine, ref in (("a.x", "osc.x_a"), ("b.x", "osc.x_b"), ("a.v", "osc.v_a"), ("b.v", "osc.v_b")):
        scale = np.max(np.abs(mono[ref]))
        assert np.max(np.abs(split[mine] - mono[ref])) <= 1e-12 * scale
    if c > 0:  # damping really acted
        assert np.max(np.abs(split["a.x"][-1000:] - split["a.x"][-1])) < 0.5 * np.max(np.abs(split["a.x"][:1000] - split["a.x"][0]))


def test_scenario_key_number():
    """The scenario as `cosim run two_mass` runs it: x_a within 1e-5 m of the closed form."""
    r = SCENARIO.make().run(SCENARIO.stop_time, SCENARIO.step, record=SCENARIO.record)
    err = SCENARIO.key_numbers(r)["max_error_x_a"]
    # leapfrog's frequency is (2/h) asin(omega h / 2): a phase lag omega^3 h^2 T / 24 at T,
    # seen on x_a with the amplitude m_b/(m_a+m_b) x_a0 of its oscillating part
    h, t_end = SCENARIO.step, SCENARIO.stop_time
    phase = (2 / h * math.asin(OMEGA * h / 2) - OMEGA) * t_end
    assert err == pytest.approx(M_B / (M_A + M_B) * 0.1 * phase, rel=0.05)


def test_step_limit_follows_parameters_set_after_build():
    """omega h = 2.001 through a mass changed after the scenario was built still warns."""
    import math

    import pytest

    from cosim.errors import StepSizeWarning
    from scenarios.two_mass import SCENARIO

    system = SCENARIO.make()
    system.set_parameter("a.m", 2.4975e-5)
    omega = math.sqrt(100.0 * (1 / 2.4975e-5 + 1 / 2.0))
    h = 1e-3
    assert omega * h > 2.0
    with pytest.warns(StepSizeWarning, match="2001 rad/s"):
        system.run(stop_time=2e-3, step=h)
