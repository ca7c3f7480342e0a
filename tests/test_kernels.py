"""The band kernels (structural.kernels) against the numpy path of the same integrator.

The kernels run compiled when numba is installed and as plain Python otherwise; either way
they must reproduce the numpy path (sparse products, dense inverse) to round-off.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import scipy.sparse as sp

from structural import kernels
from structural.integrators import CentralDifference, stable_step
from structural.pile_model import PileGeometry, PileModel, PileSpec


def _close(a, b, scale, tol=1e-12):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) <= tol * scale


def beam(n: int = 30) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """A pentadiagonal K (second differences squared) and a tridiagonal M, both SPD."""
    D = sp.diags([np.ones(n - 1), -2 * np.ones(n), np.ones(n - 1)], [-1, 0, 1])
    K = (1e4 * (D @ D) + sp.eye(n)).tocsr()
    M = (sp.diags(np.full(n, 2.0)) + 0.1 * sp.diags([np.ones(n - 1), -2 * np.ones(n), np.ones(n - 1)], [-1, 0, 1])).tocsr()
    return M, K


@pytest.mark.parametrize("shape", [(30,), (30, 2)])
def test_band_kernel_step_equals_the_numpy_step(shape):
    M, K = beam()
    c = np.linspace(0.0, 5.0, 30)
    fast = CentralDifference(M, K, c, shape=shape, kernel=True)
    ref = CentralDifference(M, K, c, shape=shape, kernel=False)
    assert fast.kernel and not ref.kernel
    rng = np.random.default_rng(4)
    w0 = 1e-2 * rng.standard_normal(shape)
    fast.reset(w0)
    ref.reset(w0)
    h = 0.9 * stable_step(M, K)
    for i in range(300):
        f = rng.standard_normal(shape) * math.sin(0.1 * i)
        fast.step(h, f)
        ref.step(h, f)
    wscale = float(np.max(np.abs(ref.w)))
    vscale = float(np.max(np.abs(ref.v_half)))
    escale = max(ref.E_kin + ref.E_strain, abs(ref.W_ext))
    assert _close(fast.w, ref.w, wscale) and _close(fast.w_prev, ref.w_prev, wscale)
    assert _close(fast.v_half, ref.v_half, vscale) and _close(fast.Kw, ref.Kw, float(np.max(np.abs(ref.Kw))))
    for name in ("E_kin", "E_strain", "W_ext", "W_damp"):
        assert _close(getattr(fast, name), getattr(ref, name), escale), name
    assert fast.W_damp > 1e-3 * escale  # the dashpots did work
    assert fast.factorisations == 1


def test_band_storage_and_factor_reproduce_the_matrix():
    M, K = beam(12)
    B = kernels.band(K)
    x = np.random.default_rng(5).standard_normal((12, 2))
    out = np.empty_like(x)
    kernels.band_matvec(B, x.ravel(), out.ravel())
    assert np.allclose(out, K @ x, rtol=1e-14, atol=1e-12 * np.abs(K).max())
    L, dinv = kernels.cholesky_band(M + sp.eye(12))
    Ld = np.diag(L[0]) + np.diag(L[1, :-1], -1) + np.diag(L[2, :-2], -2)
    assert np.allclose(Ld @ Ld.T, (M + sp.eye(12)).toarray(), rtol=1e-14, atol=1e-14)
    with pytest.raises(ValueError, match="half-bandwidth"):
        kernels.band(sp.diags([np.ones(9)], [3], shape=(12, 12)))


def test_pile_model_kernel_step_equals_the_numpy_path_with_loads_and_works():
    # a coarse pile keeps the plain-Python kernel quick where numba is missing
    spec = PileSpec(geometry=PileGeometry(pile_length=20.0, follower_length=2.0, penetration=12.0, dz=1.0),
                    sleeve_top_above_mudline=3.0, sleeve_height=2.0, gauge_depths=(1.0, 5.0, 10.0))
    fast = PileModel(spec, kernel=True)
    ref = PileModel(spec, kernel=False)
    assert fast.kernel and not ref.kernel
    ns = len(fast.sleeve_index)
    q = np.linspace(1.0, 2.0, ns)
    for m in (fast, ref):
        m.static_equilibrium(1e5, 0.0, 0.0, np.zeros(ns), np.zeros(ns))
    h = 0.9 * fast.max_step()
    # each state judged against its largest magnitude over the run: after the pulse the
    # axial velocity is twenty times below its peak, and 200 steps of round-off in two
    # solvers (dense inverse, band Cholesky) are measured against the motion, not the tail
    peak = np.zeros(4)
    for i in range(200):
        F = 1e6 * math.sin(math.pi * i / 50) ** 2 if i < 50 else 0.0
        args = (h, F, 1e3 * math.sin(0.2 * i), -5e2, 1e3 * q * math.cos(0.1 * i), -2e2 * q)
        fast.step(*args)
        ref.step(*args)
        states = (ref.w, ref.u, ref.velocity(), ref.lateral_velocity())
        peak = np.maximum(peak, [float(np.max(np.abs(x))) for x in states])
    for (a, b), scale in zip(((fast.w, ref.w), (fast.u, ref.u), (fast.velocity(), ref.velocity()),
                              (fast.lateral_velocity(), ref.lateral_velocity())), peak):
        assert _close(a, b, scale)
    scale = max(ref.E_kin_ax + ref.E_strain_ax, ref.E_kin_lat + ref.E_strain_lat, abs(ref.W_F_head))
    for name in ("E_kin_ax", "E_strain_ax", "W_ext_ax", "W_damp_ax", "E_kin_lat", "E_strain_lat", "W_ext_lat",
                 "W_damp_lat", "W_F_head", "W_Q_head", "W_sleeve"):
        assert _close(getattr(fast, name), getattr(ref, name), scale), name
    assert abs(ref.W_sleeve) > 1e-6 * scale and abs(ref.W_Q_head) > 1e-6 * scale


def test_pile_kernel_is_the_axial_and_lateral_band_steps_bit_for_bit():
    # the interleaved kernel shares loops between the three motions but must keep each
    # one's arithmetic and order: the same bits as a cd_step per integrator
    spec = PileSpec(geometry=PileGeometry(pile_length=20.0, follower_length=2.0, penetration=12.0, dz=1.0),
                    sleeve_top_above_mudline=3.0, sleeve_height=2.0, gauge_depths=(1.0, 5.0, 10.0), inclination_deg=2.0)
    m = PileModel(spec, kernel=True)
    n, ns = m.n_nodes, len(m.sleeve_index)
    q = np.linspace(1.0, 2.0, ns)
    h = 0.9 * m.max_step()
    m.static_equilibrium(1e5, 0.0, 0.0, np.zeros(ns), np.zeros(ns))
    for i in range(30):
        m.step(h, 1e5 + 1e6 * math.sin(0.1 * i) ** 2, 2e3, -1e3, 1e3 * q, -5e2 * q, 2e3 * q)
    w, w_prev, v = m.w, m._state_view(1, False), m._state_view(2, False)
    u, u_prev, vu = m.u, m._state_view(1, True), m._state_view(2, True)
    e_before = m.out[5:16].copy()
    args = (h, 3e5, 1e3, 2e3, 4e3 * q, 1e3 * q, -3e3 * q)
    f_ax, f_lat = m.loads(*args[1:])
    out_ax, out_lat = np.empty((4, n)), np.empty((4, n, 2))
    e_ax = kernels.cd_step_any(h, f_ax, w, w_prev, v, m.axial.kernel_constants(h), True, out_ax, np.empty(n))
    e_lat = kernels.cd_step_any(h, f_lat, u, u_prev, vu, m.lateral.kernel_constants(h), True, out_lat,
                                np.empty((n, 2)))
    m.step(*args)
    for a, b in ((m.w, out_ax[0]), (m._state_view(2, False), out_ax[1]), (m.u, out_lat[0]),
                 (m._state_view(2, True), out_lat[1]), (m._state_view(1, False), w)):
        np.testing.assert_array_equal(a, b)
    e = m.out[5:16]
    assert (e[0], e[1], e[5], e[6]) == (e_ax[0], e_ax[1], e_lat[0], e_lat[1])
    assert (e[2], e[3], e[7], e[8]) == (e_before[2] + e_ax[3], e_before[3] + e_ax[2], e_before[7] + e_lat[3],
                                        e_before[8] + e_lat[2])
    dw, du = out_ax[3], out_lat[3]
    sn = m.sleeve_nodes
    assert e[4] == e_before[4] + 3e5 * dw[0]
    assert e[9] == e_before[9] + (1e3 * du[0, 0] + 2e3 * du[0, 1])
    assert e[10] == pytest.approx(e_before[10] + (4e3 * q) @ du[sn, 0] + (1e3 * q) @ du[sn, 1] - (3e3 * q) @ dw[sn],
                                  rel=1e-14, abs=1e-14 * abs(e[10]))


def test_the_kernels_run_compiled_when_numba_is_installed():
    try:
        import numba  # noqa: F401
    except ImportError:
        pytest.skip("numba is not installed: the kernels run as plain Python (compared above)")
    if os.environ.get("PILECOSIM_NO_NUMBA"):
        pytest.skip("numba disabled by PILECOSIM_NO_NUMBA")
    assert kernels.NUMBA and hasattr(kernels.cd_step, "signatures")
    assert PileModel(PileSpec()).kernel


@pytest.mark.parametrize("substeps", [1, 2])
def test_hammer_kernel_path_equals_the_numpy_path_through_a_blow(substeps):
    from components.hammer import Hammer
    from structural.hammer_model import HammerModel

    spec = Hammer(dz=0.5, substeps=substeps).spec()
    fast, ref = HammerModel(spec, kernel=True), HammerModel(spec, kernel=False)
    assert fast.integrator.kernel and not ref.integrator.kernel
    h = 2e-6 * substeps
    names = ("F_head", "E_kin", "E_ram_kin", "E_strain", "E_pot", "v_ram", "W_follower")
    hist = {k: [] for k in ("fast", "ref")}
    for key, m in (("fast", fast), ("ref", ref)):
        m.initialise(0.0)
        for i in range(1500 // substeps):
            w = 0.3 * i * h * (1.0 - math.exp(-i * h / 2e-4))  # a follower top set going
            m.evaluate(w)
            hist[key].append([getattr(m, n) for n in names] + [m.w_anvil, m.d_ram_anvil])
            m.step(h, w, 0.3)
    a, b = np.array(hist["fast"]), np.array(hist["ref"])
    scale = np.max(np.abs(b), axis=0)
    assert np.all(np.max(np.abs(a - b), axis=0) <= 1e-12 * scale)
    assert fast.ram_released == ref.ram_released and fast.blow_over == ref.blow_over and ref.blow_over
    assert np.max(np.abs(fast.w - ref.w)) <= 1e-12 * np.max(np.abs(ref.w))


def test_diagonal_kernel_step_equals_the_numpy_step_with_a_step_dependent_mass():
    from structural.modal import modal_mass

    omega = np.linspace(0.0, 2e4, 40)
    c = 0.01 + 1e-6 * omega**2
    fast = CentralDifference(lambda h: modal_mass(omega, h), omega**2, c, kernel=True)
    ref = CentralDifference(lambda h: modal_mass(omega, h), omega**2, c, kernel=False)
    assert fast._diag_kernel and not ref._diag_kernel
    rng = np.random.default_rng(6)
    q0 = rng.standard_normal(40)
    fast.reset(q0)
    ref.reset(q0)
    for i in range(500):
        f = rng.standard_normal(40)
        fast.step(1e-4, f)
        ref.step(1e-4, f)
    escale = max(ref.E_kin + ref.E_strain, abs(ref.W_ext))
    assert _close(fast.w, ref.w, float(np.max(np.abs(ref.w))))
    assert _close(fast.v_half, ref.v_half, float(np.max(np.abs(ref.v_half))))
    for name in ("E_kin", "E_strain", "W_ext", "W_damp"):
        assert _close(getattr(fast, name), getattr(ref, name), escale), name


def test_template_kernel_step_equals_the_numpy_path():
    from components.template import Template

    models = []
    for kernel in (True, False):
        t = Template(damping_zeta1=0.02, damping_zeta2=0.03, damping_f1=5.0, damping_f2=200.0)
        t.setup(0.0)
        t.model.integ._diag_kernel = kernel and t.model.integ._diag_kernel
        t.model.initialise(np.array([[1e5, 2e4, 0.0, 0.0, 0.0, 0.0]]))
        models.append(t.model)
    fast, ref = models
    assert fast.integ._diag_kernel == kernels.NUMBA and not ref.integ._diag_kernel
    for i in range(300):
        loads = np.array([[1e5 * math.sin(0.05 * i), 2e4, 3e3, 1e3, -2e3, 50.0]])
        fast.step(1e-5, loads)
        ref.step(1e-5, loads)
    for a, b in ((fast.sleeve_displacement(), ref.sleeve_displacement()),
                 (fast.sleeve_velocity(), ref.sleeve_velocity())):
        assert _close(a, b, float(np.max(np.abs(b))))
    scale = max(ref.E_kin + ref.E_strain, abs(ref.W_sleeve), abs(ref.W_gravity))
    for name in ("E_kin", "E_strain", "W_sleeve", "W_gravity", "W_damp"):
        assert _close(getattr(fast, name), getattr(ref, name), scale), name
