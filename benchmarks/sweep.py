"""Wall time of a sweep of 8 single-blow cases: a Dask LocalCluster of 2 worker processes
against the serial sweep in this process, in the same run, as a ratio (target >= 1.8x).

The 8 cases: penetration 40 and 50.5 m x blow energy 18, 24, 30, 36 kJ, each run to the
scenario's own stop time (50 ms: the blow, its rebound and the stress wave's first round
trips; 5,000 macro steps of 10 us), recording what the scenario records and writing each
case's result file, as ``cosim sweep single_blow`` does.

What is timed, and what is not:
- The cluster's start and each worker's first case (imports, numba's cache loading, the
  first build) are timed apart and printed as "warm-up": a sweep pays them once per worker
  whatever its length.  The serial sweep's process has paid its own warm-up before the
  clock starts too (one throw-away case), so both ways are timed warm.
- The two ways alternate ``--repeats`` times (default 3) in fresh output directories
  (nothing skipped); the median and the spread of each are printed, and the ratio of the
  medians.  Their key numbers are compared case by case.
- A third way runs the same cases in ``--workers`` plain processes (concurrent.futures, no
  Dask) in the same repeats: its ratio to serial is the ceiling on the day, what this
  session gets of the cores (Linux shares the CPU between sessions, "autogroups", before
  processes: with another session busy, two processes of ours get about the one core that
  one process of ours gets), and Dask's wall against it is Dask's own cost.
- Every case's manifest carries its wall time and its process's CPU time: the per-case
  wall serial vs on a worker, and the CPU time each, separate "the case costs more on a
  worker" (Dask's own threads in the worker) from "the worker did not get a whole core"
  (other programs on the machine).  The ideal is printed too: the serial sweep's time over
  the busiest worker's share of the same per-case costs.  With other programs running
  (the load average is printed) the wall ratio falls well short of it.

Like Dask's workers (its nanny sets OMP/OPENBLAS/MKL_NUM_THREADS=1 before they start),
this process runs BLAS on one thread, set before numpy loads: each case then does the
same arithmetic in both sweeps, so the key numbers agree to the last bit, and the ratio
compares one core per case with one core per case.

Run:  python benchmarks/sweep.py [--stop 0.05] [--workers 2] [--repeats 3]
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

from cosim.sweep import run_case, sweep  # noqa: E402
from scenarios.single_blow import SCENARIO  # noqa: E402

GRID = {"penetration [m]": [40.0, 50.5], "E_blow [J]": [18e3, 24e3, 30e3, 36e3]}


def warm_up(out_dir: str) -> tuple[int, float]:
    """One short throw-away case in this process: imports, numba's cache, the first build."""
    t0 = time.perf_counter()
    run_case(SCENARIO, {"E_blow": 1e3}, f"warm-{os.getpid()}", out_dir, stop=1e-3, step=SCENARIO.step,
             record=SCENARIO.record)
    return os.getpid(), time.perf_counter() - t0


def plain_case(args: tuple[dict, str, float]) -> tuple[float, float]:
    """One case in a plain worker process (no Dask): its wall and CPU time."""
    params, out_dir, stop = args
    key = "plain-" + "-".join(f"{v:g}" for v in params.values())
    m = run_case(SCENARIO, params, key, out_dir, stop=stop, step=SCENARIO.step, record=SCENARIO.record)
    return m["elapsed"], m["cpu"]


def timed_plain(pool, out_dir: Path, stop: float) -> tuple[float, list[tuple[float, float]]]:
    cases = [{"penetration": p, "E_blow": e} for p in GRID["penetration [m]"] for e in GRID["E_blow [J]"]]
    t0 = time.perf_counter()
    times = list(pool.map(plain_case, [(c, str(out_dir), stop) for c in cases]))
    return time.perf_counter() - t0, times


def timed(**kw):
    t0 = time.perf_counter()
    summary = sweep(SCENARIO, GRID, progress=False, plot=False, **kw)
    wall = time.perf_counter() - t0
    bad = [r for r in summary if r["status"] != "completed"]
    if bad:
        raise SystemExit(f"benchmark: {len(bad)} case(s) did not complete: {bad[0]['error']}")
    return wall, summary


def spread(xs: list[float], unit: str = "s", fmt: str = "6.2f") -> str:
    return (f"median {statistics.median(xs):{fmt}} {unit} (min {min(xs):{fmt}}, max {max(xs):{fmt}}, "
            f"n = {len(xs)})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--stop", type=float, default=SCENARIO.stop_time, help="simulated time per case [s]")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3, help="alternate the two ways this many times")
    args = ap.parse_args()
    from distributed import Client, LocalCluster

    n_steps = round(args.stop / SCENARIO.step)
    print(f"sweep benchmark: 8 single-blow cases, {args.stop * 1e3:g} ms simulated each ({n_steps} steps of "
          f"{SCENARIO.step * 1e6:g} us), {args.workers} workers against serial, {args.repeats} repeats")
    with tempfile.TemporaryDirectory() as tmp:
        _, warm_here = warm_up(tmp)
        t0 = time.perf_counter()
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
        start = time.perf_counter() - t0
        warm_workers = [w for _, w in client.run(warm_up, tmp).values()]
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn"))
        list(pool.map(warm_up, [tmp] * args.workers))
        try:
            walls = {"serial": [], "dask": [], "plain": []}
            cases = {"serial": [], "dask": []}
            loads, busy, plain_cases = [], [], []
            for i in range(args.repeats):
                for way in ("serial", "dask"):
                    where = {"serial": True} if way == "serial" else {"scheduler": cluster.scheduler_address}
                    cpu0 = time.process_time()
                    w, summ = timed(out_dir=Path(tmp) / f"{way}{i}", stop=args.stop, **where)
                    if way == "dask":
                        busy.append((time.process_time() - cpu0) / w)
                    walls[way].append(w)
                    cases[way].append(summ)
                    loads.append(os.getloadavg()[0])
                w, times = timed_plain(pool, Path(tmp) / f"plain{i}", args.stop)
                walls["plain"].append(w)
                plain_cases += times
            same = all(a[k] == b[k] or (a[k] != a[k] and b[k] != b[k])  # nan == nan here
                       for s_sum, d_sum in zip(cases["serial"], cases["dask"])
                       for a, b in zip(s_sum, d_sum) for k in s_sum.key_numbers)
        finally:
            pool.shutdown()
            client.close()
            cluster.close()

    def per_case(way: str, col: str) -> list[float]:
        return [r[col] for summ in cases[way] for r in summ]

    def mean(xs):
        return sum(xs) / len(xs)

    ts, td = statistics.median(walls["serial"]), statistics.median(walls["dask"])
    cs_w, cs_c = mean(per_case("serial", "elapsed")), mean(per_case("serial", "cpu"))
    cd_w, cd_c = mean(per_case("dask", "elapsed")), mean(per_case("dask", "cpu"))
    n = len(cases["serial"][0])
    # per repeat: the serial sweep's time outside its cases (checks, manifests, summary) is
    # paid once by either way; the cases split over the workers, the busiest taking ceil(n/w)
    overheads = [w - sum(r["elapsed"] for r in summ) for w, summ in zip(walls["serial"], cases["serial"])]
    overhead = statistics.median(overheads)
    ideal = statistics.median([w / (o + sum(r["elapsed"] for r in summ) / n * -(-n // args.workers))
                               for w, o, summ in zip(walls["serial"], overheads, cases["serial"])])
    print(f"  warm-up (not in the ratio): this process {warm_here:5.2f} s; cluster start {start:5.2f} s, then each "
          f"worker's first case {', '.join(f'{w:.2f}' for w in warm_workers)} s (in parallel)")
    print(f"  one case, serial:      wall {cs_w:6.3f} s, CPU {cs_c:6.3f} s  ({cs_c / cs_w:4.0%} of a core)")
    print(f"  one case, on a worker: wall {cd_w:6.3f} s, CPU {cd_c:6.3f} s  ({cd_c / cd_w:4.0%} of a core; "
          f"CPU {cd_c / cs_c:4.2f}x the serial case's)")
    cp_w, cp_c = mean([w for w, _ in plain_cases]), mean([c for _, c in plain_cases])
    print(f"  one case, plain process: wall {cp_w:6.3f} s, CPU {cp_c:6.3f} s  ({cp_c / cp_w:4.0%} of a core; "
          f"CPU {cp_c / cs_c:4.2f}x the serial case's: two cases side by side, no Dask)")
    print(f"  serial sweep, this process   {spread(walls['serial'])}; outside the cases {overhead:5.2f} s (median)")
    print(f"  Dask sweep, {args.workers} workers        {spread(walls['dask'])}")
    tp = statistics.median(walls["plain"])
    print(f"  {args.workers} plain processes, no Dask  {spread(walls['plain'])}: speed-up {ts / tp:4.2f}x, "
          "the ceiling on the day (what this session gets of the cores)")
    print(f"  this process (Dask's scheduler, nannies and client) used {statistics.median(busy):4.2f} of a core "
          "during the Dask sweep (median)")
    print(f"  machine: {os.cpu_count()} cores, load average over the last minute {min(loads):.1f}-{max(loads):.1f}"
          + (" (other programs compete for the cores: the ratio understates the speed-up)"
             if max(loads) > args.workers + 0.5 else ""))
    ratios = [a / b for a, b in zip(walls["serial"], walls["dask"])]
    print(f"  speed-up serial / Dask = {ts / td:4.2f}x (ratio of medians; per repeat "
          f"{', '.join(f'{r:.2f}' for r in ratios)}); target >= 1.8x with 2 workers; "
          f"{ideal:4.2f}x if each worker had a whole core and cases cost what they cost serially; "
          f"Dask against plain processes {tp / td:4.2f}")
    print(f"  all {len(cases['serial'][0].key_numbers)} key numbers of every case identical serial vs Dask: "
          f"{'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
