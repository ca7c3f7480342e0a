"""Cost of the pile-sleeve contact per macro step, the law alone against the component.

As in the Britannia run, each step the master changes the contact's inputs twice with an
evaluate after each (the pile's, then the template's outputs arrive) and then steps it; the
inputs are written straight into the input arrays here (the master's transfers are its own
cost).  Figures in microseconds per step, all measured in this run:

* ``law, compiled``: the calls the component makes, made directly (two
  :func:`structural.kernels.contact_evaluate`, one :func:`structural.kernels.contact_step`);
* ``component``: ``Contact.evaluate`` twice and ``Contact.do_step``; the ratio to the line
  above is what the wrapper adds (target: at most 1.2);
* ``law, numpy path``: the same on :meth:`structural.contact.ContactLaw.evaluate_state`
  (what runs without numba), and ``component, numpy path``.

Run ``python benchmarks/contact_step.py [--friction 0.3]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.template_step import _per_step  # noqa: E402  (timed in alternation, best round)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--friction", type=float, default=0.0, help="Coulomb coefficient (default 0: off, as Britannia)")
    ap.add_argument("-n", type=int, default=2000, help="steps per timing round")
    args = ap.parse_args()
    from components.contact import Contact
    from structural import kernels

    rows = []
    for compiled in (True, False):
        c = Contact(clearance=1e-4, friction=args.friction)
        c.kernel = compiled
        c.setup()
        c.initialise()
        x, C, par, st = c._x, c._C, c._par, c._st
        ev, step = c._evaluate, c._step
        n = c._n
        rng = np.random.default_rng(0)
        u = 2e-4 * rng.normal(size=(64, 3 * n + 6))
        k = [0]

        def inputs() -> np.ndarray:
            k[0] = (k[0] + 1) % 64
            return u[k[0]]

        def law_step() -> None:
            w = inputs()
            x[:n] = w[:n]
            ev(x, C, par, st)
            x[n:3 * n + 6] = w[n:]
            ev(x, C, par, st)
            step(x, C, par, st)

        def comp_step() -> None:
            w = inputs()
            x[:n] = w[:n]
            c.evaluate()
            x[n:3 * n + 6] = w[n:]
            c.evaluate()
            c.do_step(0.0, 1e-5)

        rows.append((compiled, n, *_per_step([law_step, comp_step], args.n, rounds=15)))

    print(f"contact: {rows[0][1]} pile nodes in the sleeve, friction {args.friction:g}, kernels "
          f"{'compiled (numba)' if kernels.NUMBA else 'not compiled (plain Python loops)'}")
    base = rows[0][2]
    for compiled, _, t_law, t_comp in rows:
        label = "compiled  " if compiled else "numpy path"
        print(f"  law, {label}       {t_law:7.2f} us/step   ({t_law / base:5.2f} x compiled law)")
        print(f"  component, {label} {t_comp:7.2f} us/step   ({t_comp / t_law:5.2f} x its law: the wrapper adds "
              f"{100 * (t_comp / t_law - 1):+.0f} %, target <= +20 %)")


if __name__ == "__main__":
    main()
