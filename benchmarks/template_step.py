"""Cost of one macro step of the shipped template at the default mesh, beside the pile's.

Both components are built and stepped in the same run, so the ratio is meaningful on any
machine.  Figures in microseconds per step:

* ``model``: ``TemplateModel.step`` (with the sleeve outputs read, as the component does) and
  ``PileModel.step`` (compiled band kernel when numba is installed, see benchmarks/pile_step.py);
  the template steps on the one central-difference integrator's diagonal (elementwise) path;
* ``component``: ``Template.do_step`` + ``evaluate`` (accelerations) and ``Pile.do_step``;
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


def _per_step(fn, n: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


def main(n: int = 20000) -> None:
    from components.pile import Pile
    from components.template import Template

    h = 1e-5
    p = Pile()
    p.setup(0.0)
    p.initialise()
    pm = p.model
    q = np.zeros(len(pm.sleeve_index))
    t_pile_model = _per_step(lambda: pm.step(h, 1e5, 1e3, 0.0, q, q), n)
    t_pile_comp = _per_step(lambda: p.do_step(0.0, h), n)

    rows = []
    for label, params in (("default (Craig-Bampton 2 kHz)", {}), ("full model, all modes", {"reduction": "none"}),
                          ("refinement 4, Craig-Bampton 2 kHz", {"refinement": 4})):
        t = Template(**params)
        t.setup(0.0)
        t.initialise()
        t.set("F_sleeve", np.array([1e5, 2e4, 0.0]))
        m = t.model
        loads = np.array([[1e5, 2e4, 0.0, 0.0, 0.0, 0.0]])

        def model_step() -> None:
            m.step(h, loads)
            m.sleeve_displacement()
            m.sleeve_velocity()

        def comp_step() -> None:
            t.evaluate()
            t.do_step(0.0, h)

        rows.append((label, m.n_modes, t.max_step(), _per_step(model_step, n), _per_step(comp_step, n)))

    from structural import kernels

    print(f"pile: {pm.n_nodes} nodes, max_step {p.max_step():.3e} s, kernels "
          f"{'compiled (numba)' if kernels.NUMBA else 'not compiled (numpy path)'}")
    print(f"  model step      {t_pile_model:7.1f} us")
    print(f"  component step  {t_pile_comp:7.1f} us")
    for label, modes, hmax, tm, tc in rows:
        print(f"template {label}: {modes} modes, max_step {hmax:.3e} s")
        print(f"  model step      {tm:7.1f} us   ({tm / t_pile_model:.2f} x pile model)")
        print(f"  component step  {tc:7.1f} us   ({tc / t_pile_comp:.2f} x pile component)")


if __name__ == "__main__":
    main()
