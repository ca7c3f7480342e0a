"""Cost of one time step of the pile + soil component at the default mesh (dz = 0.5 m).

Figures in microseconds per step, measured in this run and printed as ratios to the
first (the baseline):

* ``model, no energies``: :meth:`structural.pile_model.PileModel.step` with
  ``energies=False`` (axial + both lateral planes, the motion only);
* ``model``: the same with the energy and work bookkeeping;
* ``component``: ``Pile.do_step`` (the model step plus publishing every output port);
* ``master``: a whole ``run_isolated`` with scripted ``F_head`` and ``Q_head_x`` and the head
  outputs recorded every step (master, script source and recording included).

Also prints the Courant limit ``max_step()``.  Run ``python benchmarks/pile_step.py``.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np


def model_loop(model: object, n: int, h: float) -> float:
    q = np.zeros(len(model.sleeve_index))
    model.step(h, 0.0, 0.0, 0.0, q, q)  # factorise once
    t0 = time.perf_counter()
    for _ in range(n):
        model.step(h, 1e5, 1e3, 0.0, q, q)
    return (time.perf_counter() - t0) / n * 1e6


def main(n: int = 20000) -> None:
    from components.pile import Pile
    from cosim.testing import run_isolated
    from structural.pile_model import PileModel

    p = Pile()
    p.setup(0.0)
    p.initialise()
    h = 5e-5
    m = p.model
    t_base = model_loop(PileModel(m.spec, energies=False), n, h)
    t_model = model_loop(m, n, h)

    p.setup(0.0)
    p.initialise()
    p.do_step(0.0, h)
    t0 = time.perf_counter()
    for i in range(n):
        p.do_step(i * h, h)
    t_comp = (time.perf_counter() - t0) / n * 1e6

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

    print(f"nodes {m.n_nodes}, sleeve nodes {len(m.sleeve_index)}, Courant limit {p.max_step():.4e} s")
    print(f"model step, no energies {t_base:7.1f} us   ratio 1.00 (baseline)")
    print(f"model step              {t_model:7.1f} us   ratio {t_model / t_base:5.2f}")
    print(f"component step          {t_comp:7.1f} us   ratio {t_comp / t_base:5.2f}")
    print(f"run_isolated            {t_master:7.1f} us   ratio {t_master / t_base:5.2f} (master, script, recording)")


if __name__ == "__main__":
    main()
