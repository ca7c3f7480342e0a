"""Cost of the hammer component per macro step, and the master's share of a run.

Usage::

    python benchmarks/hammer_step.py [--steps N] [--dz 0.25] [--substeps 1]

Four timings at the default mesh (dz = 0.25 m: 27 ram + 39 casing nodes + anvil), all
measured in this run and printed as ratios to the first:

0. *integrator*: the bare :class:`structural.integrators.CentralDifference` step on the
   hammer's matrices (the baseline: the arithmetic every step needs);
1. *model*: :meth:`structural.hammer_model.HammerModel.evaluate` + ``step`` (contacts,
   monitoring) with a scripted follower-top motion;
2. *component*: ``evaluate()`` + ``do_step()`` of :class:`components.hammer.Hammer`;
3. *run*: a full :meth:`cosim.system.System.run` of the hammer on a dashpot pile
   (:class:`components.testing_parts.DashpotPile`) recording F_head, so the master's
   propagation, recording and the pile are included.
"""

from __future__ import annotations

import argparse
import math
import time

from components.hammer import Hammer
from components.testing_parts import DashpotPile, pile_impedance
from cosim.system import System


def bare_loop(ham: Hammer, n: int, h: float) -> float:
    ham.setup(0.0)
    ham.initialise()
    t0 = time.perf_counter()
    for i in range(n):
        ham.w_head = 1.0 * i * h  # follower top moving down at 1 m/s
        ham.v_head = 1.0
        ham.evaluate()
        ham.do_step(i * h, h)
    return (time.perf_counter() - t0) / n


def model_loop(ham: Hammer, n: int, h: float) -> float:
    ham.setup(0.0)
    ham.initialise()
    m = ham.model
    t0 = time.perf_counter()
    for i in range(n):
        w = 1.0 * i * h
        m.evaluate(w)
        m.step(h, w, 1.0)
    return (time.perf_counter() - t0) / n


def integrator_loop(ham: Hammer, n: int, h: float) -> float:
    ham.setup(0.0)
    ham.initialise()
    integ = ham.model.integrator
    f = ham.model.f_g.copy()
    integ.step(h, f)
    t0 = time.perf_counter()
    for _ in range(n):
        integ.step(h, f, integ.acceleration(f))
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
          f"substeps = {args.substeps}; stable macro step <= {probe.max_step() * 1e6:.1f} us; h = {args.h * 1e6:g} us")
    base = min(integrator_loop(Hammer(**kw), args.steps, args.h) for _ in range(args.repeat))
    comp = min(bare_loop(Hammer(**kw), args.steps, args.h) for _ in range(args.repeat))
    model = min(model_loop(Hammer(**kw), args.steps, args.h) for _ in range(args.repeat))
    runs = [full_run(kw, args.steps, args.h) for _ in range(args.repeat)]
    run = min(r[0] for r in runs)
    loop = min(r[1] for r in runs)
    print(f"integrator step alone (baseline):           {base * 1e6:8.2f} us per step   ratio 1.00")
    print(f"model (evaluate + step):                    {model * 1e6:8.2f} us per step   ratio {model / base:5.2f}")
    print(f"component (evaluate + do_step):             {comp * 1e6:8.2f} us per step   ratio {comp / base:5.2f}"
          f"  (wrapper {comp / model:.2f} x model)")
    print(f"whole run (hammer + dashpot pile + master): {run * 1e6:8.2f} us per step   ratio {run / base:5.2f}"
          f"  (step loop {loop * 1e6:.2f} us; run / component {run / comp:.2f})")
    print(f"share of the run inside the hammer: {comp / run:.0%}; master + pile + recording: {1 - comp / run:.0%}")


if __name__ == "__main__":
    main()
