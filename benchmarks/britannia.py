"""Wall time of the Britannia blow (default case), against the four components' own costs.

Each component's ``do_step`` and ``evaluate`` are wrapped with a timer in the same run; the
master overhead is the run's wall time over the sum of those costs (set-up and the static
start are timed apart).  Printed: wall time, time per simulated second, us per step, each
component's share, and the ratio.  Target (issue): 0.8 s simulated in under 10 s wall.

Run:  python benchmarks/britannia.py [--stop 0.8] [--record]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cosim.observers import Observer  # noqa: E402
from scenarios.britannia import RECORD, SCENARIO  # noqa: E402


class StepClock(Observer):
    """Starts the clock (and zeroes the component timers) at the first communication
    point, after set-up and the static start; stops it at the end of the run."""

    def __init__(self, costs: dict[str, list[float]]):
        self.costs = costs
        self.t0 = self.t1 = 0.0
        self.init = time.perf_counter()

    def on_step(self, n: int, t: float) -> None:
        if n == 0:
            for acc in self.costs.values():
                acc[0] = 0.0
            self.t0 = time.perf_counter()
            self.init = self.t0 - self.init

    def on_end(self, status: str, metadata: dict[str, Any]) -> None:
        self.t1 = time.perf_counter()


def _timed(fn: Any, acc: list[float]) -> Any:
    """``fn`` with its time added to ``acc[0]``; calls nested in another timed call of the
    same component (the contact's do_step calls its evaluate) are counted once."""
    clock = time.perf_counter

    def wrapper(*args: Any) -> Any:
        if acc[1]:
            return fn(*args)
        acc[1] = 1.0
        t0 = clock()
        try:
            return fn(*args)
        finally:
            acc[0] += clock() - t0
            acc[1] = 0.0

    return wrapper


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--stop", type=float, default=0.8, help="simulated time, s (default 0.8)")
    ap.add_argument("--record", action="store_true", help="record the scenario's default ports (default: nothing)")
    args = ap.parse_args()
    h = SCENARIO.step
    n = round(args.stop / h)
    t0 = time.perf_counter()
    system = SCENARIO.make()
    t_build = time.perf_counter() - t0
    costs: dict[str, list[float]] = {}
    for name, comp in system.components.items():
        acc = costs[name] = [0.0, 0.0]
        comp.do_step = _timed(comp.do_step, acc)  # type: ignore[method-assign]
        comp.evaluate = _timed(comp.evaluate, acc)  # type: ignore[method-assign]
    clock = StepClock(costs)
    system.run(args.stop, h, record=RECORD if args.record else [], progress=False, observers=[clock])
    wall = clock.t1 - clock.t0  # the stepping only; set-up and static start apart
    t_init = clock.init
    own_steps = sum(a[0] for a in costs.values())
    print(f"britannia (default case): {args.stop:g} s simulated, h = {h:g} s, {n} steps, "
          f"recording {'the default ports' if args.record else 'nothing'}")
    print(f"  build {t_build:.2f} s; set-up + coupled static start {t_init:.2f} s")
    print(f"  stepping wall time      {wall:8.2f} s   ({wall / n * 1e6:6.1f} us/step, {wall / args.stop:6.2f} s per simulated s)")
    print(f"  components' own cost    {own_steps:8.2f} s   ({own_steps / n * 1e6:6.1f} us/step)")
    for name, acc in sorted(costs.items(), key=lambda kv: -kv[1][0]):
        print(f"    {name:9s} {acc[0]:8.2f} s   {acc[0] / n * 1e6:7.1f} us/step   {100 * acc[0] / own_steps:5.1f} %")
    print(f"  ratio wall / components' own cost = {wall / own_steps:5.3f}  (master overhead {100 * (wall / own_steps - 1):.1f} %)")
    print(f"  target: 0.8 s simulated in < 10 s wall -> {wall / args.stop * 0.8:.2f} s for 0.8 s")


if __name__ == "__main__":
    main()
