"""Cost of one macro step of the shipped template at the default mesh, beside the pile's.

Everything is built and timed in the same run (in alternation, best of several rounds: load
from other processes only ever adds time), so the ratios are meaningful on any machine.
Figures in microseconds per step:

* ``model``: what the component asks of :class:`structural.template_model.TemplateModel`
  per step, called directly: ``accelerations_into`` (the feedthrough outputs) and ``step``
  (which brings the sleeve motion along); ``PileModel.step`` for the pile;
* ``component``: ``Template.evaluate`` + ``Template.do_step``, and ``Pile.do_step``; the
  ratio component / model is what the wrapper adds (target: at most 1.2);
* ``component, energies unread``: the same after ``select_outputs`` without the energy
  outputs (they then read NaN; nothing else changes);
* for the template also the full model (``reduction="none"``) and a finer mesh
  (``refinement=4``) with the default Craig-Bampton cut-off, to show what the reduction buys.

Run ``python benchmarks/template_step.py``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _per_step(fns, n: int, rounds: int = 9) -> list[float]:
    """us per call of each of ``fns``, timed in alternation (a burst of load from other
    processes then hits all of them alike), the best round kept (load only ever adds time)."""
    best = [float("inf")] * len(fns)
    for fn in fns:
        fn()
    for _ in range(rounds):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            for _ in range(n):
                fn()
            best[i] = min(best[i], (time.perf_counter() - t0) / n * 1e6)
    return best


def main(n: int = 2000) -> None:
    from components.pile import Pile
    from components.template import Template
    from structural import kernels

    h = 1e-5
    p = Pile()
    p.setup(0.0)
    p.initialise()
    pm = p.model
    q = np.zeros(len(pm.sleeve_index))
    t_pile_model, t_pile_comp = _per_step([lambda: pm.step(h, 1e5, 1e3, 0.0, q, q), lambda: p.do_step(0.0, h)], n)

    rows = []
    for label, params in (("default (Craig-Bampton 2 kHz)", {}), ("full model, all modes", {"reduction": "none"}),
                          ("refinement 4, Craig-Bampton 2 kHz", {"refinement": 4})):
        t = Template(**params)
        t.setup(0.0)
        t.initialise()
        t.set("F_sleeve", np.array([1e5, 2e4, 0.0]))
        m = t.model
        loads = np.array([1e5, 2e4, 0.0, 0.0, 0.0, 0.0])
        quiet = Template(**params)
        quiet.setup(0.0)
        quiet.select_outputs(frozenset({"u_sleeve", "rot_sleeve", "v_sleeve", "omega_sleeve", "a_sleeve",
                                        "alpha_sleeve", "a_accel"}))
        quiet.initialise()
        quiet.set("F_sleeve", np.array([1e5, 2e4, 0.0]))

        def model_step() -> None:
            m.accelerations_into(loads)
            m.step(h, loads)

        def comp_step() -> None:
            t.evaluate()
            t.do_step(0.0, h)

        def quiet_step() -> None:
            quiet.evaluate()
            quiet.do_step(0.0, h)

        rows.append((label, m.n_modes, t.max_step(), *_per_step([model_step, comp_step, quiet_step], n)))

    print(f"pile: {pm.n_nodes} nodes, max_step {p.max_step():.3e} s, kernels "
          f"{'compiled (numba)' if kernels.NUMBA else 'not compiled (numpy path)'}")
    print(f"  model step      {t_pile_model:7.1f} us")
    print(f"  component step  {t_pile_comp:7.1f} us   ({t_pile_comp / t_pile_model:.2f} x its model)")
    for label, modes, hmax, tm, tc, tq in rows:
        print(f"template {label}: {modes} modes, max_step {hmax:.3e} s")
        print(f"  model step      {tm:7.1f} us   ({tm / t_pile_model:.2f} x pile model)")
        print(f"  component step  {tc:7.1f} us   ({tc / tm:.2f} x its model, target <= 1.20; "
              f"{tc / t_pile_comp:.2f} x pile component)")
        print(f"    energies unread {tq:5.1f} us   ({tq / tm:.2f} x its model)")


if __name__ == "__main__":
    main()
