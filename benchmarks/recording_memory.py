"""Peak memory of recording a long run: streamed to HDF5 against held in memory.

A component with 50 scalar outputs runs 1e6 steps (a 10 s blow at h = 10 us would be
this size); each variant runs in its own process so its peak RSS (``ru_maxrss``) is its
own.  Printed: the peak RSS of each variant, the bare interpreter-plus-imports baseline,
the recording's size (rows x ports x 8 B) and the file size, and their ratios.  The
streamed run should stay under 500 MB whatever the length (its buffer is one chunk).

    python benchmarks/recording_memory.py [--steps 1000000] [--ports 50] [--skip-memory]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, resource, sys, time, warnings
sys.path.insert(0, {root!r})
import attrs
from cosim.component import Component, component
from cosim.ports import output_port
from cosim.system import System

N_PORTS, STEPS, MODE, OUT = {ports}, {steps}, {mode!r}, {out!r}
fields = {{f"y{{i}}": output_port(0.0, unit="m") for i in range(N_PORTS)}}
Many = component(type("Many", (Component,), {{"__annotations__": {{k: float for k in fields}}, **fields,
                                             "do_step": lambda self, t, h: self.__dict__.update(y0=t + h)}}))
s = System("many")
s.add("c", Many())
t0 = time.perf_counter()
if MODE != "baseline":
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = s.run(STEPS * 1e-5, 1e-5, progress=False, output=OUT if MODE == "h5" else None)
    rows = len(r.time)
else:
    rows = 0
wall = time.perf_counter() - t0
print(json.dumps({{"peak_kB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "rows": rows, "wall": wall}}))
"""


def run(mode: str, steps: int, ports: int, out: str) -> dict:
    env = dict(os.environ, PILECOSIM_MEMORY_LIMIT="1e12")  # let the in-memory variant allocate
    code = CHILD.format(root=str(ROOT), ports=ports, steps=steps, mode=mode, out=out)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    if done.returncode:
        raise SystemExit(f"{mode}: {done.stderr.strip().splitlines()[-1]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--ports", type=int, default=50)
    ap.add_argument("--skip-memory", action="store_true", help="skip the in-memory variant")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        out = str(Path(d) / "many.h5")
        base = run("baseline", args.steps, args.ports, out)
        h5 = run("h5", args.steps, args.ports, out)
        size = Path(out).stat().st_size
        mem = None if args.skip_memory else run("memory", args.steps, args.ports, out)
    rows = args.steps + 1
    data_mb = rows * (args.ports + 1) * 8 / 1e6
    mb = lambda kb: kb / 1024  # noqa: E731  (ru_maxrss is in KiB on Linux)
    print(f"recording: {rows} rows x {args.ports} ports (+ time) = {data_mb:.0f} MB of float64; "
          f"HDF5 file {size / 1e6:.0f} MB ({size / 1e6 / data_mb:.3f} x the data)")
    print(f"peak RSS, interpreter + imports (baseline): {mb(base['peak_kB']):.0f} MB")
    print(f"peak RSS, streamed to HDF5:                 {mb(h5['peak_kB']):.0f} MB "
          f"({mb(h5['peak_kB'] - base['peak_kB']):.0f} MB above baseline = "
          f"{mb(h5['peak_kB'] - base['peak_kB']) / (size / 1e6):.3f} x the file size; {h5['wall']:.1f} s)  "
          f"{'under' if mb(h5['peak_kB']) < 500 else 'OVER'} 500 MB")
    if mem is not None:
        print(f"peak RSS, held in memory:                   {mb(mem['peak_kB']):.0f} MB "
              f"({mb(mem['peak_kB'] - base['peak_kB']):.0f} MB above baseline = "
              f"{mb(mem['peak_kB'] - base['peak_kB']) / data_mb:.2f} x the data; {mem['wall']:.1f} s)")
        print(f"streamed / in-memory peak above baseline: "
              f"{(h5['peak_kB'] - base['peak_kB']) / max(1, mem['peak_kB'] - base['peak_kB']):.3f}; "
              f"wall time ratio streamed / in-memory: {h5['wall'] / mem['wall']:.2f}")


if __name__ == "__main__":
    t = time.perf_counter()
    main()
    print(f"(benchmark took {time.perf_counter() - t:.0f} s)")
