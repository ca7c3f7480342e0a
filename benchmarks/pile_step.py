"""Cost of one time step of the pile + soil at the default mesh (dz = 0.5 m), against the
compiled kernel of the same scheme timed in the same run.

Figures in microseconds per step (best of ``--repeat``), printed with their ratios:

* ``kernel floor``: :func:`structural.kernels.pile_step` called from a compiled loop, many
  steps per call on the model's packed buffers (no Python at all: the floor of the
  compiled scheme, energies included; needs numba);
* ``kernel floor, no energies``: the same without the energy and work bookkeeping;
* ``kernel, one call per step``: the same kernel called from Python once per step;
* ``model``: :meth:`structural.pile_model.PileModel.step` with and without the energy and
  work bookkeeping (target: within 2x of the floor);
* ``numpy model``: the same model on the pure-numpy path (no kernel; the reference the
  tests compare the kernel with; its step also refreshes every output, as the kernel does);
* ``component``: ``Pile.do_step`` (model step plus publishing every output port; target:
  at most 20 % above the model step), and with ``select_outputs`` of a coupled run that
  records no energy (head and sleeve motion: the bookkeeping skipped), against the model
  step without energies;
* ``run_isolated``: a whole run with scripted ``F_head`` and ``Q_head_x`` and the head
  outputs recorded every step (master, script source and recording included).

Run ``python benchmarks/pile_step.py [--steps N]``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def per_step(fn, n: int, repeat: int) -> float:
    fn()
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n * 1e6)
    return best


def kernel_args(m, h: float) -> tuple:
    """The arguments of one kernel step, on copies of the model's packed buffers."""
    return (True, m.energies, h, 1e5, 1e3, 0.0, m.inputs.copy(), m.sleeve_nodes.start, m._constants(h), m._S.copy(),
            m._work.copy(), m.EA_e, m.dz, m._i_head, m.gauges, m.out.copy())


def kernel_times(m, h: float, n: int, repeat: int) -> tuple[float, float]:
    """(floor, one call per step) of the pile kernel on the model's own constants and state."""
    from structural import kernels

    args = kernel_args(m, h)
    one = per_step(lambda: kernels.pile_step(*args), n, repeat)
    if not kernels.NUMBA:
        return math.nan, one
    import numba

    @numba.njit
    def loop(steps, args):
        # the state advances in place: the same arithmetic as one call per step, no Python
        for _ in range(steps):
            kernels.pile_step(*args)
        return args[-1][0]

    loop(2, args)
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        loop(n, args)
        best = min(best, (time.perf_counter() - t0) / n * 1e6)
    return best, one


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    n, rep = args.steps, args.repeat
    from components.pile import Pile
    from cosim.testing import run_isolated
    from structural import kernels
    from structural.pile_model import PileModel

    p = Pile()
    p.setup(0.0)
    p.initialise()
    h = 5e-5
    m = p.model
    q = np.zeros(len(m.sleeve_index))

    numpy_model = PileModel(m.spec, kernel=False)
    noen = PileModel(m.spec, energies=False)
    for model in (m, noen, numpy_model):
        model.step(h, 0.0, 0.0, 0.0, q, q)  # factorise once
    # the component as a coupled run reads it: head and sleeve motion, no energy recorded
    sel = Pile()
    sel.setup(0.0)
    sel.select_outputs(frozenset({"w_head", "v_head", "u_sleeve_x", "u_sleeve_y", "du_sleeve_x", "du_sleeve_y"}))
    sel.initialise()
    for c in (p, sel):
        c.F_head, c.Q_head_x = 1e5, 1e3
        c.do_step(0.0, h)
    variants = {
        "model": lambda: m.step(h, 1e5, 1e3, 0.0, q, q),
        "noen": lambda: noen.step(h, 1e5, 1e3, 0.0, q, q),
        "numpy": lambda: numpy_model.step(h, 1e5, 1e3, 0.0, q, q),
        "comp": lambda: p.do_step(0.0, h),
        "sel": lambda: sel.do_step(0.0, h),
    }
    t = {k: math.inf for k in variants}
    t_floor = t_one = t_floor0 = math.inf
    for _ in range(rep):  # round robin, so that the machine's load hits every variant alike
        if m.kernel:
            f1, o1 = kernel_times(m, h, n, 1)
            t_floor, t_one = min(t_floor, f1), min(t_one, o1)
            t_floor0 = min(t_floor0, kernel_times(noen, h, n, 1)[0])
        for k, fn in variants.items():
            t[k] = min(t[k], per_step(fn, n, 1))
    t_model, t_noen, t_numpy, t_comp, t_sel = t["model"], t["noen"], t["numpy"], t["comp"], t["sel"]

    T = 2e-3
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.perf_counter()
        run_isolated(
            Pile(), step=h, stop_time=n * h, progress=False,
            inputs={"F_head": lambda t: 1e6 * math.sin(math.pi * t / T) ** 2 if t < T else 0.0, "Q_head_x": 1e3},
            record=["dut.w_head", "dut.v_head", "dut.u_sleeve_x"],
        )
        t_master = (time.perf_counter() - t0) / n * 1e6

    base = t_floor if math.isfinite(t_floor) and m.kernel else t_model
    print(f"nodes {m.n_nodes}, sleeve nodes {len(m.sleeve_index)}, Courant limit {p.max_step():.4e} s; "
          f"kernels {'compiled (numba)' if kernels.NUMBA else 'NOT compiled (numba missing): numpy path'}")
    print(f"kernel floor (compiled loop)   {t_floor:7.2f} us   ratio 1.00 (baseline)")
    print(f"kernel floor, no energies      {t_floor0:7.2f} us   ratio {t_floor0 / base:5.2f}")
    print(f"kernel, one call per step      {t_one:7.2f} us   ratio {t_one / base:5.2f}")
    print(f"model step, no energies        {t_noen:7.2f} us   ratio {t_noen / base:5.2f}  ({t_noen / t_floor0:4.2f}x "
          f"its floor; target <= 2: {'met' if t_noen <= 2 * t_floor0 else 'NOT met'})")
    print(f"model step                     {t_model:7.2f} us   ratio {t_model / base:5.2f}  (target <= 2: "
          f"{'met' if t_model <= 2 * base else 'NOT met'})")
    print(f"numpy model step (no kernel)   {t_numpy:7.2f} us   ratio {t_numpy / base:5.2f}")
    print(f"component step                 {t_comp:7.2f} us   ratio {t_comp / base:5.2f}  (wrapper "
          f"+{(t_comp / t_model - 1) * 100:.0f} % over the model; target <= 20 %)")
    print(f"component, energies unselected {t_sel:7.2f} us   ratio {t_sel / base:5.2f}  (wrapper "
          f"+{(t_sel / t_noen - 1) * 100:.0f} % over the model without energies; target <= 20 %)")
    print(f"run_isolated                   {t_master:7.2f} us   ratio {t_master / base:5.2f} (master, script, recording)")


if __name__ == "__main__":
    main()
