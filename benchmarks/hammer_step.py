"""Cost of the hammer per macro step against a compiled kernel of the same scheme.

Usage::

    python benchmarks/hammer_step.py [--steps N] [--dz 0.25] [--substeps 1]

Timings at the default mesh (dz = 0.25 m: 27 ram + 39 casing nodes + anvil), all measured
in this run (best of ``--repeat``) and printed as ratios to the first:

0. *compiled floor*: the hammer's whole step (contacts, loads, monitoring, leapfrog kick)
   from :mod:`structural.kernels` in one compiled loop, many steps per call (needs numba);
   and the model's own kernel ``hammer_macro`` (the same plus the staggered energies, the
   outputs, the work bookkeeping and the contact-event test) in one compiled loop;
1. *model*: :meth:`structural.hammer_model.HammerModel.evaluate` + ``step`` with a
   scripted follower-top motion (target: within 3x of the floor);
2. *numpy model*: the same on the pure-numpy path (no kernel);
3. *component*: ``evaluate()`` + ``do_step()`` of :class:`components.hammer.Hammer`
   (target: at most 20 % above the model);
4. *run*: a full :meth:`cosim.system.System.run` of the hammer on a dashpot pile
   (:class:`components.testing_parts.DashpotPile`) recording F_head, so the master's
   propagation, recording and the pile are included.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from components.hammer import Hammer  # noqa: E402
from structural.hammer_model import HammerModel  # noqa: E402
from components.testing_parts import DashpotPile, pile_impedance  # noqa: E402
from cosim.system import System  # noqa: E402
from structural import kernels  # noqa: E402


def component_loop(ham: Hammer, n: int, h: float) -> float:
    ham.setup(0.0)
    ham.initialise()
    t0 = time.perf_counter()
    for i in range(n):
        ham.w_head = 1.0 * i * h  # follower top moving down at 1 m/s
        ham.v_head = 1.0
        ham.evaluate()
        ham.do_step(i * h, h)
    return (time.perf_counter() - t0) / n


def model_loop(ham: Hammer, n: int, h: float, kernel: bool = True) -> float:
    m = HammerModel(ham.spec(), kernel=kernel)
    m.initialise(0.0)
    t0 = time.perf_counter()
    for i in range(n):
        w = 1.0 * i * h
        m.evaluate(w)
        m.step(h, w, 1.0)
    return (time.perf_counter() - t0) / n


def floor_loop(ham: Hammer, n: int, h: float) -> float:
    """The same scheme compiled end to end: per step the three contact springs, the loads,
    the monitoring (``hammer_monitor``) and the kick (``cd_kick``)."""
    if not kernels.NUMBA:
        return math.nan
    import numba

    ham.setup(0.0)
    ham.initialise()
    m = ham.model
    s = m.spec
    C = m.integrator.kernel_constants(h)

    @numba.njit
    def loop(steps, h, C, w, v, Kw, f_g, m_row, nR, iR, iS, iA, kA, kH):
        n = w.shape[0]
        loads, a, vm, Mv, out = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty((3, n))
        acc = 0.0
        for i in range(steps):
            w_f = 1.0 * i * h
            p_ra = max(kA * (w[iR] - w[iA]), 0.0)
            p_sh = max(kH * (w[iS] - w[iA]), 0.0)
            f = max(kA * (w[iA] - w_f), 0.0)
            loads[:] = f_g
            loads[iR] -= p_ra
            loads[iS] -= p_sh
            loads[iA] += p_ra + p_sh - f
            e = kernels.hammer_monitor(C, loads, Kw, w, v, 0.5 * h, nR, m_row, f_g, a, vm, Mv)
            kernels.cd_kick(h, h, a, w, v, C, out)
            w[:] = out[0]
            v[:] = out[1]
            Kw[:] = out[2]
            acc += e[1] + f
        return acc

    integ = m.integrator
    args = (h, C, integ.w.copy(), m.v0_vec.copy(), integ.Kw.copy(), m.f_g, m.m_row, m.nR, m.iR, m.iS, m.iA, s.k_A, s.k_H)
    loop(2, *args)
    args = (h, C, integ.w.copy(), m.v0_vec.copy(), integ.Kw.copy(), m.f_g, m.m_row, m.nR, m.iR, m.iS, m.iA, s.k_A, s.k_H)
    t0 = time.perf_counter()
    loop(n, *args)
    return (time.perf_counter() - t0) / n


def macro_floor_loop(ham: Hammer, n: int, h: float) -> float:
    """The model's own kernel (``hammer_macro``: outputs, bookkeeping, step, event test)
    called from one compiled loop, many steps per call: the floor of exactly the model's
    compiled arithmetic, without Python or dispatch."""
    if not kernels.NUMBA:
        return math.nan
    import numba

    @numba.njit
    def loop(steps, h, CG, R, V, F, sc):
        g = 0
        for i in range(steps):
            kernels.hammer_macro(CG, R, V, F, sc, g, 1.0 * i * h, h, h)
            for k in range(5):
                F[0, k] = F[1, k]
            g = (g + 1) % 3
        return sc[48]

    m = HammerModel(ham.spec())
    m.initialise(0.0)
    m.evaluate(0.0)  # the state into the kernel's ring
    args = (h, m._CG, m._R.copy(), m._V.copy(), m._F.copy(), m._sc.copy())
    loop(2, *args)
    args = (h, m._CG, m._R.copy(), m._V.copy(), m._F.copy(), m._sc.copy())
    t0 = time.perf_counter()
    loop(n, *args)
    return (time.perf_counter() - t0) / n


def full_run(kw: dict, n: int, h: float) -> tuple[float, float]:
    s = System("bench")
    s.add("pile", DashpotPile(Z=pile_impedance(math.pi * (0.9144 - 0.0254) * 0.0254), k=1e9))
    s.add("hammer", Hammer(**kw))
    s.connect("hammer.F_head", "pile.F_head")
    s.connect("pile.w_head", "hammer.w_head")
    s.connect("pile.v_head", "hammer.v_head")
    t0 = time.perf_counter()
    r = s.run(n * h, h, record=["hammer.F_head"], progress=False)
    wall = time.perf_counter() - t0
    return wall / n, r.metadata["wall_time"] / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--dz", type=float, default=0.25)
    ap.add_argument("--substeps", type=int, default=1)
    ap.add_argument("--h", type=float, default=1e-6, help="macro step (s)")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many")
    args = ap.parse_args()
    kw = dict(dz=args.dz, substeps=args.substeps)
    probe = Hammer(**kw)
    probe.setup(0.0)
    m = probe.model
    print(f"hammer mesh: dz = {args.dz} m, {m.nR} ram + {m.nC} casing nodes + anvil = {m.n} DOF; "
          f"substeps = {args.substeps}; stable macro step <= {probe.max_step() * 1e6:.1f} us; h = {args.h * 1e6:g} us; "
          f"kernels {'compiled (numba)' if kernels.NUMBA else 'NOT compiled (numba missing)'}")
    N, R = args.steps, args.repeat
    t = {k: math.inf for k in ("floor", "macro", "model", "numpy", "comp")}
    for _ in range(R):  # round robin: the machine's load hits every variant alike
        t["floor"] = min(t["floor"], floor_loop(Hammer(**kw), N, args.h))
        t["macro"] = min(t["macro"], macro_floor_loop(Hammer(**kw), N, args.h))
        t["model"] = min(t["model"], model_loop(Hammer(**kw), N, args.h))
        t["numpy"] = min(t["numpy"], model_loop(Hammer(**kw), N, args.h, kernel=False))
        t["comp"] = min(t["comp"], component_loop(Hammer(**kw), N, args.h))
    runs = [full_run(kw, N, args.h) for _ in range(R)]
    run = min(r[0] for r in runs)
    loop = min(r[1] for r in runs)
    base = t["floor"] if math.isfinite(t["floor"]) else t["model"]
    us = {k: v * 1e6 for k, v in t.items()}
    print(f"compiled floor (whole step, one loop):      {us['floor']:8.2f} us per step   ratio 1.00")
    print(f"model's own kernel (hammer_macro, one loop): {us['macro']:7.2f} us per step   ratio {t['macro'] / base:5.2f}"
          f"  (model / this: {t['model'] / t['macro']:.2f})")
    print(f"model (evaluate + step):                    {us['model']:8.2f} us per step   ratio {t['model'] / base:5.2f}"
          f"  (target <= 3: {'met' if t['model'] <= 3 * base else 'NOT met'})")
    print(f"numpy model (no kernel):                    {us['numpy']:8.2f} us per step   ratio {t['numpy'] / base:5.2f}")
    print(f"component (evaluate + do_step):             {us['comp']:8.2f} us per step   ratio {t['comp'] / base:5.2f}"
          f"  (wrapper +{(t['comp'] / t['model'] - 1) * 100:.0f} % over the model; target <= 20 %)")
    print(f"whole run (hammer + dashpot pile + master): {run * 1e6:8.2f} us per step   ratio {run / base:5.2f}"
          f"  (step loop {loop * 1e6:.2f} us; run / component {run / t['comp']:.2f})")


if __name__ == "__main__":
    main()
