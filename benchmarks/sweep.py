"""Wall time of a sweep of 8 single-blow cases: a Dask LocalCluster of 2 worker processes
against the serial sweep in this process, in the same run, as a ratio (target >= 1.8x).

The 8 cases: penetration 40 and 50.5 m x blow energy 18, 24, 30, 36 kJ, each run to a
short stop time (default 10 ms) so that the benchmark takes seconds.  The cluster is
started and its workers import the scenario before the timed sweep (printed apart: an
engineer's sweep of 20 one-second blows pays it once); every case is run in both sweeps
(fresh output directories, nothing skipped) and their key numbers are compared.

Like Dask's workers (its nanny sets OMP/OPENBLAS/MKL_NUM_THREADS=1 before they start),
this process runs BLAS on one thread, set before numpy loads: each case then does the
same arithmetic in both sweeps, so the key numbers agree to the last bit, and the ratio
compares one core per case with one core per case.  (With multi-threaded BLAS the serial
sweep's numbers differ from the workers' in the last digits, about 1e-14 relative, from
the order of the sums in the dense solves.)

Run:  python benchmarks/sweep.py [--stop 0.01] [--workers 2] [--repeats 1]
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

from cosim.sweep import sweep  # noqa: E402
from scenarios.single_blow import SCENARIO  # noqa: E402

GRID = {"penetration [m]": [40.0, 50.5], "E_blow [J]": [18e3, 24e3, 30e3, 36e3]}


def timed(**kw):
    t0 = time.perf_counter()
    summary = sweep(SCENARIO, GRID, progress=False, plot=False, **kw)
    wall = time.perf_counter() - t0
    bad = [r for r in summary if r["status"] != "completed"]
    if bad:
        raise SystemExit(f"benchmark: {len(bad)} case(s) did not complete: {bad[0]['error']}")
    return wall, summary


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--stop", type=float, default=0.01, help="simulated time per case [s]")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=1, help="best of N for each way")
    args = ap.parse_args()
    from distributed import Client, LocalCluster

    n_steps = round(args.stop / SCENARIO.step)
    print(f"sweep benchmark: 8 single-blow cases, {args.stop * 1e3:g} ms each ({n_steps} steps of "
          f"{SCENARIO.step * 1e6:g} us), {args.workers} workers against serial; best of {args.repeats}")
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    client = Client(cluster)
    client.run(lambda: __import__("scenarios.single_blow"))
    start = time.perf_counter() - t0
    try:
        serial, dask = [], []
        with tempfile.TemporaryDirectory() as tmp:
            for i in range(args.repeats):
                w, s_sum = timed(serial=True, out_dir=Path(tmp) / f"serial{i}", stop=args.stop)
                serial.append(w)
                w, d_sum = timed(scheduler=cluster.scheduler_address, out_dir=Path(tmp) / f"dask{i}", stop=args.stop)
                dask.append(w)
            same = all(a[k] == b[k] or (a[k] != a[k] and b[k] != b[k])  # nan == nan here
                       for a, b in zip(s_sum, d_sum) for k in s_sum.key_numbers)
            case_time = sum(r["elapsed"] for r in s_sum) / len(s_sum)
            case_time_dask = sum(r["elapsed"] for r in d_sum) / len(d_sum)
    finally:
        client.close()
        cluster.close()
    ts, td = min(serial), min(dask)
    print(f"  cluster start + workers import the scenario  {start:6.2f} s  (once per sweep, not in the ratio)")
    print(f"  one case, mean: serial {case_time:6.3f} s, on a worker {case_time_dask:6.3f} s "
          "(more on a worker: the two compete for the cores with whatever else runs)")
    print(f"  serial sweep, this process                   {ts:6.2f} s")
    print(f"  Dask sweep, {args.workers} workers                        {td:6.2f} s")
    load = os.getloadavg()[0]
    print(f"  machine: {os.cpu_count()} cores, load average {load:.1f} over the last minute"
          + (" (other work competes for the cores: the ratio understates the speed-up)" if load > 1.5 else ""))
    print(f"  speed-up serial / Dask = {ts / td:4.2f}x  (target >= 1.8x with 2 workers)")
    print(f"  all {len(s_sum.key_numbers)} key numbers of every case identical serial vs Dask: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
