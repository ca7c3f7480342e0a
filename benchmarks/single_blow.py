"""Wall time of 50 ms of simulated blow: co-simulated hammer + pile against the same two
building blocks stepped as one component (components.hammer_pile.HammerPile), in the same
process, as a ratio.  Target: co-simulation costs at most 1.3x the single component.

Run:  python benchmarks/single_blow.py [--repeats N]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from scenarios.single_blow import SCENARIO  # noqa: E402


def wall(monolithic: bool, record: list[str] | None) -> float:
    system = SCENARIO.make(monolithic=monolithic)
    if record is not None and monolithic:
        record = [f"mono.{p}" for p in record]
    t0 = time.perf_counter()
    system.run(SCENARIO.stop_time, SCENARIO.step, record=record, progress=False)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    n = round(SCENARIO.stop_time / SCENARIO.step)
    print(f"single blow: {SCENARIO.stop_time * 1e3:g} ms simulated, h = {SCENARIO.step:g} s, {n} steps; best of {args.repeats}")
    cases = (("the scenario's default recording", list(SCENARIO.record or [])),
             ("recording every scalar output", None), ("recording nothing", []))
    for label, record in cases:
        co = min(wall(False, record) for _ in range(args.repeats))
        mono = min(wall(True, record) for _ in range(args.repeats))
        print(f"  {label}:")
        print(f"    single component   {mono:7.3f} s  ({mono / n * 1e6:6.1f} us/step)")
        print(f"    co-simulation      {co:7.3f} s  ({co / n * 1e6:6.1f} us/step)")
        print(f"    ratio co-sim / single component = {co / mono:5.3f}  (target <= 1.3)")


if __name__ == "__main__":
    main()
