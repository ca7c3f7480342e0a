"""The one integrator's diagonal path (modal coordinates) against the scheme it must be."""

from __future__ import annotations

import math

import numpy as np

from structural.integrators import CentralDifference
from structural.modal import modal_mass


def test_step_dependent_modal_mass_is_gautschis_two_step_recursion():
    # q_{n+1} - 2 cos(omega h) q_n + q_{n-1} = 2 (1 - cos(omega h)) / omega^2 f_n, exactly
    omega = np.array([0.0, 3.0, 40.0, 900.0])
    h = 3e-3  # omega h = 2.7 for the last mode: far beyond 2, still exact for its own stiffness
    integ = CentralDifference(lambda hh: modal_mass(omega, hh), omega**2)
    rng = np.random.default_rng(1)
    q0 = rng.standard_normal(4)
    integ.reset(q0)
    qs = [q0]
    fs = []
    for i in range(400):
        f = np.array([1.0, -2.0, 5.0, 50.0]) * math.sin(0.05 * i)
        fs.append(f)
        integ.step(h, f)
        qs.append(integ.w)
    q = np.array(qs)
    f = np.array(fs)
    c = np.cos(omega * h)
    gain = np.where(omega > 0, 2 * (1 - c) / np.where(omega > 0, omega, 1.0) ** 2, h * h)
    lhs = q[2:] - 2 * c * q[1:-1] + q[:-2]
    assert np.max(np.abs(lhs - gain * f[1:])) < 1e-12 * np.max(np.abs(q))
    # the first step from rest: q_1 = q_0 + h^2/mu (f_0 - omega^2 q_0)
    mu = modal_mass(omega, h)
    assert np.allclose(q[1], q0 + h * h / mu * (f[0] - omega**2 * q0), rtol=1e-14, atol=0)


def test_diagonal_path_equals_the_matrix_path_and_its_energy_closes():
    rng = np.random.default_rng(2)
    m = rng.uniform(1.0, 3.0, 6)
    k = rng.uniform(10.0, 1e3, 6)
    c = rng.uniform(0.0, 2.0, 6)
    fast = CentralDifference(m, k, c)
    ref = CentralDifference(np.diag(m), np.diag(k), c)
    w0 = rng.standard_normal(6)
    fast.reset(w0)
    ref.reset(w0)
    h = 0.5 * 2 / math.sqrt(np.max(k / m))
    E0 = fast.E_strain
    for i in range(300):
        f = rng.standard_normal(6)
        fast.step(h, f)
        ref.step(h, f)
        closure = fast.E_kin + fast.E_strain - E0 - fast.W_ext + fast.W_damp
        assert abs(closure) < 1e-12 * (fast.E_kin + fast.E_strain + abs(fast.W_ext))
    for name in ("w", "v_half", "E_kin", "E_strain", "W_ext", "W_damp"):
        a, b = np.asarray(getattr(fast, name)), np.asarray(getattr(ref, name))
        assert np.max(np.abs(a - b)) <= 1e-12 * max(np.max(np.abs(b)), 1e-300), name
    f = rng.standard_normal(6)
    assert np.allclose(fast.increment(h, f), ref.increment(h, f), rtol=1e-13, atol=0)
