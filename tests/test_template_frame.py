"""The 3D beam element and frame assembly against closed forms (issue 8, verification).

Each test asserts a number that beam theory fixes: a cantilever's tip deflection, the
frequencies of a simply supported span for three beam theories with a fitted convergence
rate, free-free axial and torsion frequencies, and the exactness of rigid offsets.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from structural.frame import (Element, Mesh, assemble, beam_matrices, free_dofs, offset_matrix, rigid_body_mass,
                              rotation)
from structural.sections import INCH, STEEL, tube

PILE = tube(36 * INCH, 1 * INCH)


def test_one_timoshenko_element_gives_the_exact_cantilever_tip_deflection() -> None:
    L, P = 2.0, 100e3
    K, _ = beam_matrices(L, PILE, STEEL)
    free = np.arange(6, 12)
    Kf = K[np.ix_(free, free)]
    for dof, I, kappa in ((1, PILE.Iz, PILE.kappa_y), (2, PILE.Iy, PILE.kappa_z)):
        f = np.zeros(6)
        f[dof] = P
        tip = np.linalg.solve(Kf, f)[dof]
        exact = P * L**3 / (3 * STEEL.E * I) + P * L / (kappa * STEEL.G * PILE.A)
        assert tip == pytest.approx(exact, rel=1e-12)
    # and the shear part is not negligible here (so the check is a Timoshenko check)
    assert (P * L / (PILE.kappa_z * STEEL.G * PILE.A)) / exact > 0.05


def test_element_in_any_direction_gives_the_same_tip_deflection() -> None:
    L, P = 2.0, 100e3
    d = np.array([1.0, 2.0, -0.5]) / math.sqrt(5.25)
    mesh = Mesh(coords=np.array([[0.0, 0, 0], L * d]), names=("a", "b"), elements=(Element(0, 1, PILE),),
                fixed=tuple(range(6)))
    mats = assemble(mesh, STEEL)
    free = free_dofs(mesh)
    R = rotation(mesh.coords[0], mesh.coords[1])
    f = np.zeros(12)
    f[6:9] = P * R[2]  # along the element's local z
    u = np.zeros(12)
    u[free] = np.linalg.solve(mats.K[free][:, free].toarray(), f[free])
    exact = P * L**3 / (3 * STEEL.E * PILE.Iy) + P * L / (PILE.kappa_z * STEEL.G * PILE.A)
    assert u[6:9] @ R[2] == pytest.approx(exact, rel=1e-10)


def _line(L: float, n: int, section=PILE) -> tuple[Mesh, np.ndarray]:
    x = np.linspace(0.0, L, n + 1)
    coords = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    els = tuple(Element(k, k + 1, section) for k in range(n))
    return Mesh(coords=coords, names=tuple(f"n{k}" for k in range(n + 1)), elements=els), x


def _eig(mesh: Mesh, fixed: list[int], **options: bool) -> np.ndarray:
    mats = assemble(mesh, STEEL, **options)
    keep = np.setdiff1d(np.arange(mesh.n_dof), fixed)
    w2 = sla.eigh(mats.K[keep][:, keep].toarray(), mats.M[keep][:, keep].toarray(), eigvals_only=True)
    return np.sqrt(np.maximum(w2, 0.0))


def _simply_supported(n: int, **options: bool) -> np.ndarray:
    """Bending in x-z only (w, ry), pinned ends, 10 m span."""
    mesh, _ = _line(10.0, n)
    fixed = [6 * k + d for k in range(n + 1) for d in (0, 1, 3, 5)] + [2, 6 * n + 2]
    return _eig(mesh, fixed, **options)[:3]


def _ss_closed_forms(L: float, modes: int = 3) -> dict[str, np.ndarray]:
    E, G, rho = STEEL.E, STEEL.G, STEEL.rho
    A, I, kappa = PILE.A, PILE.Iy, PILE.kappa_z
    k = np.arange(1, modes + 1) * math.pi / L
    eb = k**2 * math.sqrt(E * I / (rho * A))
    ray = np.sqrt(E * I * k**4 / (rho * A * (1 + I / A * k**2)))
    # Timoshenko: (rho^2 I/(kappa G)) w^4 - (rho A + rho I k^2 (1 + E/(kappa G))) w^2 + E I k^4 = 0, lower root
    a = rho**2 * I / (kappa * G)
    b = -(rho * A + rho * I * k**2 * (1 + E / (kappa * G)))
    c = E * I * k**4
    tim = np.sqrt((-b - np.sqrt(b * b - 4 * a * c)) / (2 * a))
    return {"euler_bernoulli": eb, "rayleigh": ray, "timoshenko": tim}


THEORIES = {
    "euler_bernoulli": {"shear": False, "rotary_inertia": False},
    "rayleigh": {"shear": False, "rotary_inertia": True},
    "timoshenko": {"shear": True, "rotary_inertia": True},
}


def _converged(values: list[np.ndarray], ns: np.ndarray, exact: np.ndarray, p: float) -> tuple[float, np.ndarray]:
    """Fitted convergence rate (third mode) and the Richardson limit (order ``p``) of the two finest meshes."""
    err = np.array([np.abs(v / exact - 1) for v in values])
    rate = -np.polyfit(np.log(ns), np.log(err[:, 2]), 1)[0]
    r = ns[-1] / ns[-2]
    limit = values[-1] + (values[-1] - values[-2]) / (r**p - 1)
    return rate, limit


# Euler-Bernoulli and Rayleigh: cubic shape functions with consistent mass, eigenvalue error
# h^4.  Timoshenko (interdependent interpolation): the shear strain is constant in each
# element, so the shear energy, and with it the frequencies, converge as h^2.
RATES = {"euler_bernoulli": 4.0, "rayleigh": 4.0, "timoshenko": 2.0}


@pytest.mark.parametrize("theory", list(THEORIES))
def test_simply_supported_span_converges_to_closed_form_at_fitted_rate(theory: str) -> None:
    exact = _ss_closed_forms(10.0)[theory]
    ns = np.array([16, 32, 64])
    values = [_simply_supported(n, **THEORIES[theory]) for n in ns]
    rate, limit = _converged(values, ns, exact, RATES[theory])
    assert abs(rate - RATES[theory]) < 0.15
    np.testing.assert_allclose(limit, exact, rtol=3e-6)
    assert np.abs(values[-1] / exact - 1).max() < (1e-6 if RATES[theory] == 4 else 3e-4)


def test_the_three_beam_theories_differ_as_theory_says() -> None:
    forms = _ss_closed_forms(10.0)
    ns = np.array([16, 32, 64])
    fe = {t: _converged([_simply_supported(n, **o) for n in ns], ns, forms[t], RATES[t])[1] for t, o in THEORIES.items()}
    # rotary inertia lowers, shear lowers further: EB > Rayleigh > Timoshenko, mode by mode
    assert np.all(fe["euler_bernoulli"] > fe["rayleigh"]) and np.all(fe["rayleigh"] > fe["timoshenko"])
    for t in ("rayleigh", "timoshenko"):
        drop_fe = 1 - fe[t] / fe["euler_bernoulli"]
        drop_exact = 1 - forms[t] / forms["euler_bernoulli"]
        np.testing.assert_allclose(drop_fe, drop_exact, rtol=1e-4)
    # the drops grow with the mode number (shorter waves) and shear dominates rotary inertia
    drop_t = 1 - forms["timoshenko"] / forms["euler_bernoulli"]
    drop_r = 1 - forms["rayleigh"] / forms["euler_bernoulli"]
    assert np.all(np.diff(drop_t) > 0) and np.all(drop_t > 2 * drop_r)


def _free_free(n: int, kind: str, **options: bool) -> np.ndarray:
    L = 10.0
    mesh, _ = _line(L, n)
    keepdof = 0 if kind == "axial" else 3
    fixed = [6 * k + d for k in range(n + 1) for d in range(6) if d != keepdof]
    w = _eig(mesh, fixed, **options)
    return w[1:4]  # skip the rigid-body mode


def test_free_free_axial_and_torsion_frequencies() -> None:
    L = 10.0
    n = np.arange(1, 4)
    c = STEEL.wave_speed
    rod = n * c / (2 * L) * 2 * math.pi
    tors = n / (2 * L) * math.sqrt(STEEL.G * PILE.J / (STEEL.rho * PILE.Ip)) * 2 * math.pi
    k = n * math.pi / L
    rl = c * k / np.sqrt(1 + STEEL.nu**2 * PILE.Ip / PILE.A * k**2)  # Rayleigh-Love (eq. 3.64)
    for exact, kind, opts in ((rod, "axial", {"rayleigh_love": False}), (rl, "axial", {}), (tors, "torsion", {})):
        ns = np.array([16, 32, 64])
        values = [_free_free(m, kind, **opts) for m in ns]
        rate, limit = _converged(values, ns, exact, 2.0)
        assert abs(rate - 2.0) < 0.05  # linear elements, consistent mass: h^2
        np.testing.assert_allclose(limit, exact, rtol=1e-6)
        assert np.abs(values[-1] / exact - 1).max() < 1e-3
    # the Rayleigh-Love inertia lowers the axial frequencies, the more the higher the mode
    assert np.all(np.diff(1 - rl / rod) > 0)


def test_member_with_offsets_equals_the_member_with_explicit_rigid_bodies() -> None:
    girder = PILE
    pa, pb = np.array([0.0, 0.0, 0.0]), np.array([3.0, 1.0, 0.2])
    ex = (pb - pa) / np.linalg.norm(pb - pa)
    oa, ob = 0.5 * ex + np.array([0.0, 0.0, 0.3]), -0.6 * ex + np.array([0.1, 0.0, -0.2])
    body = rigid_body_mass(2000.0, [900.0, 800.0, 700.0])
    with_offsets = Mesh(coords=np.array([pa, pb]), names=("a", "b"),
                        elements=(Element(0, 1, girder, tuple(oa), tuple(ob)),), bodies={0: body, 1: body})
    explicit = Mesh(coords=np.array([pa, pa + oa, pb + ob, pb]), names=("a", "a'", "b'", "b"),
                    elements=(Element(1, 2, girder),), bodies={0: body, 3: body})
    m1 = assemble(with_offsets, STEEL)
    m2 = assemble(explicit, STEEL)
    # explicit rigid bodies: a' and b' move with a and b (the global constraint, built separately)
    T = np.zeros((24, 12))
    T[0:6, 0:6] = np.eye(6)
    T[6:12, 0:6] = offset_matrix(oa, oa)[:6, :6]
    T[12:18, 6:12] = offset_matrix(ob, ob)[:6, :6]
    T[18:24, 6:12] = np.eye(6)
    for a, b in ((m1.K, m2.K), (m1.M, m2.M)):
        ref = T.T @ b.toarray() @ T
        assert np.abs(a.toarray() - ref).max() <= 1e-12 * np.abs(ref).max()
    # the offset is a finite-rotation-free rigid arm: a rotation of a moves a' by theta x o
    th = np.array([1e-3, -2e-3, 5e-4])
    u = T @ np.r_[np.zeros(3), th, np.zeros(6)]
    np.testing.assert_allclose(u[6:9], np.cross(th, oa), rtol=1e-14)


@pytest.mark.parametrize("n", [1, 3])
def test_flange_bending_torsion_is_a_member_term_independent_of_subdivision(n: int) -> None:
    from structural.sections import plate_girder

    girder = plate_girder(1.5, 0.6, 0.05, 0.04)
    L, T = 2.6, 1e5
    mesh, _ = _line(L, n, girder)
    mesh = Mesh(coords=mesh.coords, names=mesh.names,
                elements=mesh.elements + (Element(0, n, girder, warping=True),), fixed=tuple(range(6)))
    mats = assemble(mesh, STEEL)
    free = free_dofs(mesh)
    f = np.zeros(mesh.n_dof)
    f[6 * n + 3] = T
    u = np.zeros(mesh.n_dof)
    u[free] = np.linalg.solve(mats.K[free][:, free].toarray(), f[free])
    k = STEEL.G * girder.J / L + 12 * STEEL.E * girder.Cw / L**3  # eq. C.41: GJ/L + 6 E I_fl h^2 / L^3
    assert T / u[6 * n + 3] == pytest.approx(k, rel=1e-12)
