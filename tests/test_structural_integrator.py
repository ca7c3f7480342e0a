"""structural.integrators and structural.stepcache: the one central-difference integrator."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp

from structural.integrators import CentralDifference, stable_step
from structural.stepcache import StepCache


def chain(n: int = 12, m: float = 2.0, k: float = 1e4, rayleigh: float = 0.1) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Free-free spring chain with a Rayleigh-Love-like coupling in the mass matrix."""
    D = sp.diags([-np.ones(n - 1), np.ones(n - 1)], [0, 1], shape=(n - 1, n))
    M = sp.diags(np.full(n, m)) + rayleigh * m * (D.T @ D)
    K = k * (D.T @ D)
    return M.tocsr(), K.tocsr()


def test_discrete_energy_closes_to_round_off_with_damping_and_a_full_mass_matrix():
    M, K = chain()
    K = K + sp.diags(np.linspace(0, 2e3, 12))  # grounded somewhere
    c = np.linspace(0.0, 30.0, 12)
    integ = CentralDifference(M, K, c)
    rng = np.random.default_rng(3)
    integ.reset(1e-3 * rng.standard_normal(12))
    h = 0.5 * stable_step(M, K)
    E0 = integ.E_strain
    errs, scale = [], 0.0
    for i in range(2000):
        f = np.zeros(12)
        f[0] = 50.0 * math.sin(0.01 * i)
        integ.step(h, f)
        total = integ.E_kin + integ.E_strain - E0 - integ.W_ext + integ.W_damp
        scale = max(scale, integ.E_kin + integ.E_strain, abs(integ.W_ext))
        errs.append(abs(total))
    assert integ.W_damp > 0.1 * scale  # the dashpots did work
    assert max(errs) < 1e-12 * scale


def test_second_order_convergence_of_a_damped_oscillator_from_an_initial_velocity():
    m, c, k, v0 = 1.0, 0.4, 100.0, 2.0
    wn = math.sqrt(k / m)
    zeta = c / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - zeta**2)
    T = 2.0

    def exact(t: float) -> tuple[float, float]:
        e = math.exp(-zeta * wn * t)
        w = v0 / wd * e * math.sin(wd * t)
        v = v0 * e * (math.cos(wd * t) - zeta * wn / wd * math.sin(wd * t))
        return w, v

    hs = np.array([4e-3, 2e-3, 1e-3, 5e-4])
    errs = []
    for h in hs:
        integ = CentralDifference(np.array([[m]]), np.array([[k]]), np.array([c]))
        integ.reset(np.zeros(1), v0=np.array([v0]))
        n = round(T / h)
        ew = ev = eva = 0.0
        for i in range(n):
            integ.step(h, np.zeros(1))
            t = (i + 1) * h  # time from the step counter
            w, v = exact(t)
            ew = max(ew, abs(integ.w[0] - w))
            eva = max(eva, abs(integ.velocity(np.zeros(1))[0] - v))
            if i > 0:
                ev = max(ev, abs(integ.velocity()[0] - v))
        errs.append((ew, ev, eva))
    rates = np.polyfit(np.log(hs), np.log(np.array(errs)), 1)[0]
    np.testing.assert_allclose(rates, 2.0, atol=0.1)


def test_block_state_is_independent_columns_and_bookkeeping_does_not_change_the_motion():
    M, K = chain()
    c = np.full(12, 5.0)
    rng = np.random.default_rng(5)
    u0 = 1e-3 * rng.standard_normal((12, 2))
    both = CentralDifference(M, K, c, shape=(12, 2))
    both.reset(u0)
    cols = [CentralDifference(M, K, c, energies=(j == 0)) for j in range(2)]
    for j, col in enumerate(cols):
        col.reset(u0[:, j])
    h = 0.9 * stable_step(M, K)
    for i in range(200):
        f = np.zeros((12, 2))
        f[3] = (math.sin(0.1 * i), -2.0)
        both.step(h, f)
        for j, col in enumerate(cols):
            col.step(h, f[:, j])
    for j, col in enumerate(cols):
        np.testing.assert_allclose(both.w[:, j], col.w, rtol=1e-12, atol=1e-18)
    # energies=False: the same motion, bit for bit
    ref = CentralDifference(M, K, c, energies=True)
    ref.reset(u0[:, 1])
    for i in range(200):
        f = np.zeros(12)
        f[3] = -2.0
        ref.step(h, f)
    assert np.array_equal(ref.w, cols[1].w) and cols[1].E_kin == 0.0


def test_stable_step_of_a_spring_chain_and_the_limit_is_sharp():
    n, m, k = 12, 2.0, 1e4
    M, K = chain(n, m, k, rayleigh=0.0)
    h_exact = 2.0 / math.sqrt(4 * k / m * math.sin((n - 1) * math.pi / (2 * n)) ** 2)
    assert stable_step(M, K) == pytest.approx(h_exact, rel=1e-12)
    assert stable_step(M, 0 * K) == math.inf
    rng = np.random.default_rng(0)
    w0 = rng.standard_normal(n)
    for factor, stable in ((0.99, True), (1.01, False)):
        integ = CentralDifference(M, K)
        integ.reset(w0)
        with np.errstate(all="ignore"):
            for _ in range(3000):
                integ.step(factor * h_exact, np.zeros(n))
        assert bool(np.all(np.abs(integ.w) < 1e3)) == stable


def test_step_cache_reuses_the_factorisation_for_steps_equal_to_round_off():
    built = []
    cache = StepCache(lambda h: built.append(h) or h, rtol=1e-9)
    h = 1e-5
    assert cache.get(h) == h
    assert cache.get(math.nextafter(h, 1.0)) == h  # one ulp larger: an FMI host's step
    assert cache.get(3 * (h / 3)) == h
    assert cache.builds == 1
    cache.get(1.001e-5)
    assert cache.builds == 2 and len(built) == 2
    # an integrator stepping with sizes one ulp apart factorises once
    M, K = chain()
    integ = CentralDifference(M, K, np.ones(12))
    for i in range(10):
        integ.step(h if i % 2 else math.nextafter(h, 0.0), np.zeros(12))
    assert integ.factorisations == 1


def test_bad_shapes_are_refused():
    M, K = chain()
    with pytest.raises(ValueError, match="dashpot"):
        CentralDifference(M, K, np.ones(5))
    with pytest.raises(ValueError, match="shape"):
        CentralDifference(M, K, shape=(11, 2))
