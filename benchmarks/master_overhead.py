"""Master overhead, measured against baselines run in the same process.

(1) Native: a ring of N trivial components (y <- u each step, one connection each) under
    the master, against a bare Python loop making the same attribute transfers and
    do_step calls.  Printed: master cost per component-step and per connection beyond the
    bare loop, and the ratio of the two runs.  Target: <= 3 us per component-step.
(2) FMU hosting: see benchmarks/fmu_hosting.py (a pythonfmu-exported component under the
    master against a raw fmpy FMU2Slave loop on the same FMU).  Target: within 1.5x.

Run:  python benchmarks/master_overhead.py [--steps N] [--components N]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cosim import Component, System, component, input_port, output_port  # noqa: E402


@component
class Relay(Component):
    """Trivial component: its output at t_{n+1} is its input at t_n."""

    u: float = input_port(0.0, unit="1")
    y: float = output_port(0.0, unit="1")

    def do_step(self, t: float, h: float) -> None:
        self.y = self.u + 1.0


def ring(n_comp: int) -> System:
    system = System("ring")
    for i in range(n_comp):
        system.add(f"c{i}", Relay())
    for i in range(n_comp):
        system.connect(f"c{i}.y", f"c{(i + 1) % n_comp}.u")
    return system


def bare_loop(n_comp: int, n_steps: int, h: float) -> float:
    comps = [Relay() for _ in range(n_comp)]
    for c in comps:
        c.setup(0.0)
    pairs = [(comps[i], comps[(i + 1) % n_comp]) for i in range(n_comp)]
    t0 = time.perf_counter()
    for n in range(n_steps):
        t = n * h
        for src, dst in pairs:
            dst.u = src.y
        for c in comps:
            c.do_step(t, h)
    return time.perf_counter() - t0


def master_run(n_comp: int, n_steps: int, h: float, record: list[str] | None) -> float:
    system = ring(n_comp)
    t0 = time.perf_counter()
    system.run(n_steps * h, h, record=record, progress=False)
    return time.perf_counter() - t0


def native_overhead(n_comp: int = 10, n_steps: int = 20000, repeats: int = 3) -> dict[str, float]:
    h = 1e-3
    bare = min(bare_loop(n_comp, n_steps, h) for _ in range(repeats))
    plain = min(master_run(n_comp, n_steps, h, []) for _ in range(repeats))
    recorded = min(master_run(n_comp, n_steps, h, None) for _ in range(repeats))
    cs = n_comp * n_steps
    return {
        "bare_us_per_component_step": bare / cs * 1e6,
        "master_us_per_component_step": plain / cs * 1e6,
        "overhead_us_per_component_step": (plain - bare) / cs * 1e6,
        # one connection per component in the ring, so per-connection cost is the same figure
        "overhead_us_per_connection": (plain - bare) / cs * 1e6,
        "recording_us_per_component_step": (recorded - plain) / cs * 1e6,
        "ratio_master_to_bare": plain / bare,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--components", type=int, default=10)
    ap.add_argument("--no-fmu", action="store_true", help="skip the FMU hosting part")
    args = ap.parse_args()
    r = native_overhead(args.components, args.steps)
    print(f"(1) native master, {args.components} components x {args.steps} steps (baseline: bare Python loop)")
    print(f"    bare loop                 {r['bare_us_per_component_step']:7.3f} us per component-step")
    print(f"    master                    {r['master_us_per_component_step']:7.3f} us per component-step")
    print(f"    overhead                  {r['overhead_us_per_component_step']:7.3f} us per component-step (target <= 3)")
    print(f"    overhead per connection   {r['overhead_us_per_connection']:7.3f} us")
    print(f"    recording every step adds {r['recording_us_per_component_step']:7.3f} us per component-step")
    print(f"    ratio master / bare       {r['ratio_master_to_bare']:7.2f}")
    if not args.no_fmu:
        try:
            from fmu_hosting import fmu_hosting  # type: ignore[import-not-found]
        except ImportError as exc:
            print(f"(2) FMU hosting: not available ({exc})")
            return
        f = fmu_hosting()
        print("(2) FMU hosting (baseline: raw fmpy FMU2Slave loop on the same FMU)")
        for k, v in f.items():
            print(f"    {k:32s} {v:9.3f}" if isinstance(v, float) else f"    {k:32s} {v}")


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    main()
