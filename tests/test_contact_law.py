"""The contact law (structural.contact): interpolation, segments, linear limit, no tension, balance."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from structural.contact import ContactLaw, ContactSpec, _segment_means, lagrange_basis, segment_bounds

THESIS = np.array([-0.75, -0.25, 0.25, 0.75])  # four nodes, 0.5 m apart, in a 1.5 m sleeve


def law(depths=THESIS, top=-0.75, bottom=0.75, **kw) -> ContactLaw:
    return ContactLaw(ContactSpec(**kw), np.asarray(depths, float), top, bottom)


@pytest.mark.parametrize("nodes", [THESIS, np.array([-0.6, -0.1, 0.4]), np.linspace(-0.7, 0.7, 8)])
def test_lagrange_exact_for_polynomials_of_its_degree(nodes: np.ndarray) -> None:
    rng = np.random.default_rng(1)
    coeffs = rng.normal(size=nodes.size)  # degree n - 1
    x = np.linspace(-0.75, 0.75, 31)
    got = lagrange_basis(nodes, x) @ np.polyval(coeffs, nodes)
    np.testing.assert_allclose(got, np.polyval(coeffs, x), rtol=0, atol=1e-12 * np.abs(coeffs).sum() * 10)


@pytest.mark.parametrize("nodes", [THESIS, np.linspace(-0.7, 0.7, 8)])
def test_segment_means_exact(nodes: np.ndarray) -> None:
    edges = segment_bounds(nodes, -0.75, 0.75)
    B = _segment_means(nodes, edges)
    p = np.polynomial.Polynomial(np.random.default_rng(2).normal(size=nodes.size))  # degree n - 1
    P = p.integ()
    exact = (P(edges[1:]) - P(edges[:-1])) / np.diff(edges)
    np.testing.assert_allclose(B @ p(nodes), exact, atol=1e-12)
    np.testing.assert_allclose(B.sum(axis=1), 1.0, atol=1e-14)


def test_thesis_segments_and_linear_relative_displacement() -> None:
    lw = law(stiffness=3.0e9, mode="one_sided")
    np.testing.assert_allclose(lw.lengths, [0.25, 0.5, 0.5, 0.25])
    # linear pile field u = a + b d, sleeve at rest: C.57 gives F_s = K' int_s (a + b d) dd exactly
    a, b = 3e-4, 1e-4  # positive over the whole sleeve: every segment closed
    st_ = lw.evaluate(a + b * THESIS, np.zeros(4), np.zeros(3), np.zeros(3))
    Kp = 3.0e9 / 1.5
    e = lw.edges
    F_seg = Kp * (a * np.diff(e) + b * np.diff(e**2) / 2)
    np.testing.assert_allclose(st_.f_segment, np.maximum(F_seg, 0), rtol=1e-12)
    # total force and moment on the sleeve: eq. 3.71 with the linear field
    np.testing.assert_allclose(st_.F_sleeve[0], Kp * a * 1.5, rtol=1e-12)
    # each segment's force acts at its centroid c_s: M_y = sum F_s c_s, which is the continuous
    # K' b int d^2 dd less K' b sum L_s^3/12 (the lumping of each segment)
    c = lw.centroids
    np.testing.assert_allclose(st_.M_sleeve[1], F_seg @ c, rtol=1e-12)
    L = lw.lengths
    np.testing.assert_allclose(st_.M_sleeve[1], Kp * b * (2 * 0.75**3 / 3 - np.sum(L**3) / 12), rtol=1e-12)


def _generalised(lw: ContactLaw, y: np.ndarray) -> np.ndarray:
    n = lw.depths.size
    s = lw.evaluate(y[:n], y[n:2 * n], y[2 * n:2 * n + 3], y[2 * n + 3:])
    return np.concatenate([s.q_x, s.q_y, s.F_sleeve, s.M_sleeve])


def rigid_modes(d: np.ndarray) -> np.ndarray:
    n, z = d.size, np.zeros(d.size)
    one = np.ones(n)
    modes = [
        np.r_[one, z, 1, 0, 0, 0, 0, 0],  # x translation of both
        np.r_[z, one, 0, 1, 0, 0, 0, 0],  # y translation
        np.r_[d, z, 0, 0, 0, 0, 1, 0],  # rotation about y: dx = rot_y d
        np.r_[z, -d, 0, 0, 0, 1, 0, 0],  # rotation about x: dy = -rot_x d
        np.r_[z, z, 0, 0, 1, 0, 0, 0],  # sleeve along z (no friction)
        np.r_[z, z, 0, 0, 0, 0, 0, 1],  # sleeve about its axis
    ]
    return np.array(modes).T


@pytest.mark.parametrize("depths", [THESIS, np.array([-0.7, -0.2, 0.3]), np.linspace(-0.75, 0.75, 7)])
def test_linear_case_is_a_symmetric_psd_spring_with_rigid_null_space(depths: np.ndarray) -> None:
    lw = law(depths, stiffness=2.1e9, mode="radial", clearance=0.0)
    n = depths.size
    dim = 2 * n + 6
    rng = np.random.default_rng(3)
    # linear: f(y1 + y2) = f(y1) + f(y2), f(c y) = c f(y)
    y1, y2 = rng.normal(size=dim) * 1e-3, rng.normal(size=dim) * 1e-3
    f1, f2 = _generalised(lw, y1), _generalised(lw, y2)
    np.testing.assert_allclose(_generalised(lw, y1 + y2), f1 + f2, atol=1e-9 * np.abs(f1).max())
    Kmat = -np.column_stack([_generalised(lw, e) for e in np.eye(dim)])
    np.testing.assert_allclose(Kmat, Kmat.T, atol=1e-12 * np.abs(Kmat).max())
    ev = np.linalg.eigvalsh(0.5 * (Kmat + Kmat.T))
    scale = ev.max()
    assert ev.min() > -1e-12 * scale
    assert np.sum(ev < 1e-10 * scale) == 6
    R = rigid_modes(depths)
    np.testing.assert_allclose(Kmat @ R, 0.0, atol=1e-10 * scale)


_f = st.floats(-1e-2, 1e-2, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(_f, min_size=14, max_size=14),
    st.sampled_from(["radial", "one_sided"]),
    st.floats(0.0, 5e-3),
    st.floats(-180.0, 180.0),
)
def test_no_tension_and_balance_for_random_inputs(y: list[float], mode: str, gap: float, az: float) -> None:
    lw = law(stiffness=2.1e9, mode=mode, clearance=gap, azimuth_deg=az)
    y = np.asarray(y)
    u_x, u_y, u_s, rot = y[:4], y[4:8], y[8:11], y[11:14]
    s = lw.evaluate(u_x, u_y, u_s, rot)
    r_x, r_y = lw.relative(u_x, u_y, u_s, rot)
    f_x, f_y = np.linalg.solve(lw.B.T, s.q_x), np.linalg.solve(lw.B.T, s.q_y)  # segment forces on the pile
    # no tension: each segment's force on the pile opposes the pile moving into the wall
    assert np.all(f_x * r_x + f_y * r_y <= 1e-9)
    assert np.all(s.f_segment >= 0.0)
    if mode == "radial":
        np.testing.assert_array_equal(s.active, (np.hypot(r_x, r_y) > gap).astype(float))
    # action = -reaction, with moment about the reference point
    np.testing.assert_allclose(s.F_sleeve, -np.array([s.q_x.sum(), s.q_y.sum(), 0.0]), atol=1e-6)
    np.testing.assert_allclose(s.M_sleeve[:2], [THESIS @ s.q_y, -(THESIS @ s.q_x)], atol=1e-6)
    # the moment equals the one from the spring energy (work-consistent): sum_s F_s centroid_s
    np.testing.assert_allclose(s.M_sleeve[1], -(f_x @ lw.centroids), rtol=1e-9, atol=1e-6)


@settings(max_examples=100, deadline=None)
@given(st.lists(_f, min_size=14, max_size=14), st.sampled_from(["radial", "one_sided"]), st.floats(0.0, 5e-3))
def test_force_continuous_in_the_inputs(y: list[float], mode: str, gap: float) -> None:
    lw = law(stiffness=2.1e9, mode=mode, clearance=gap)
    y = np.asarray(y)
    dy = np.random.default_rng(4).normal(size=14)
    dy *= 1e-9 / np.linalg.norm(dy)
    g0, g1 = _generalised(lw, y), _generalised(lw, y + dy)
    # Lipschitz with the linear stiffness bound: |df| <= c K |dy|
    assert np.linalg.norm(g1 - g0) <= 10 * 2.1e9 * 1e-9


def test_thesis_law_is_eq_3_70() -> None:
    """one_sided, azimuth 0, g = 0: q = -K'(u - x_sleeve) H(.) per segment in x only."""
    lw = law(stiffness=2.1e9, mode="one_sided")
    u = np.array([2e-3, 1e-3, -1e-3, -2e-3])  # pile pushes +x at the top, pulls away below
    s = lw.evaluate(u, np.full(4, 5e-3), np.zeros(3), np.zeros(3))
    np.testing.assert_array_equal(s.active, [1, 1, 0, 0])
    np.testing.assert_array_equal(s.q_y, 0.0)  # one plane
    Kp = 2.1e9 / 1.5
    r = lw.B @ u
    np.testing.assert_allclose(s.f_segment, Kp * lw.lengths * np.maximum(r, 0), rtol=1e-12)


def test_too_few_nodes_is_a_clear_error() -> None:
    from structural.checks import SpecError

    with pytest.raises(SpecError, match="at least 2"):
        law(np.array([0.1]))


def test_friction_is_regularised_coulomb_and_balanced() -> None:
    mu, v_reg = 0.4, 1e-3
    lw = law(stiffness=2.1e9, mode="radial", clearance=0.0, friction=mu, friction_velocity=v_reg)
    u = np.full(4, 1e-4)  # uniform radial press: every segment closed, normal force k_s * 1e-4
    for v_rel in (2e-2, -2e-2, 3e-4):
        s = lw.evaluate(u, np.zeros(4), np.zeros(3), np.zeros(3), v_z=np.full(4, v_rel + 0.01), v_s=np.array([0, 0, 0.01]))
        N = 2.1e9 * 1e-4
        # total friction on the pile opposes the relative velocity: -mu N tanh(v_rel / v_reg)
        assert s.q_z.sum() == pytest.approx(-mu * N * np.tanh(v_rel / v_reg), rel=1e-12)
        assert s.F_sleeve[2] == pytest.approx(-s.q_z.sum(), rel=1e-15)
        assert s.M_sleeve[2] == 0.0
    off = law(stiffness=2.1e9).evaluate(u, np.zeros(4), np.zeros(3), np.zeros(3), v_z=np.ones(4), v_s=np.zeros(3))
    np.testing.assert_array_equal(off.q_z, 0.0)  # default: no friction
