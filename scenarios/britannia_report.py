"""Britannia sweeps: Table 5.1 (work and impulse to the sleeve per stiffness) and Fig. 5.8
(sleeve displacement against penetration at constant stiffness), from several runs.

    python -m scenarios.britannia_report table [--out DIR] [--stop S]
    python -m scenarios.britannia_report penetration [--out DIR] [--stop S] [--K N_PER_M]

``table`` runs 40 m penetration at 0.21, 2.1 and 21 GN/m, each for the first lateral
natural period of the pile with that contact (:func:`scenarios.britannia.lateral_period`)
unless ``--stop`` is given, and writes ``britannia_table_5_1.{txt,csv}`` beside the
thesis's values.  ``penetration`` runs 40 and 50.5 m at one stiffness and draws Fig. 5.8.
A run's result file (``britannia_<case>.npz``) is reused when present.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

from cosim.result import Result
from scenarios import britannia as B

__all__ = ["run_case", "table_5_1", "scaling_exponent", "main"]


def run_case(out: Path, stop: float, progress: bool = True, **options: Any) -> Result:
    """The Britannia blow for ``options`` (scenario options), cached as an .npz in ``out``."""
    tag = "_".join(f"{k}{v:g}" for k, v in sorted(options.items())) or "default"
    path = Path(out) / f"britannia_{tag}_{stop:g}s.npz"
    if path.exists():
        return Result.load(path)
    system = B.SCENARIO.make(**options)
    return system.run(stop, B.SCENARIO.step, record=B.RECORD, progress=progress, output=str(path))


def transfer(result: Result, period: float) -> dict[str, float]:
    """Work (J) and impulse (N s) passed to the sleeve in ``[0, period]``: the total work of
    the contact on the sleeve, the work of its dynamic part (static force subtracted), the
    largest work reached, and the impulse of the dynamic force."""
    t = result.time
    m = t <= period + 1e-12
    e = B._horizontal(result)
    F = result["contact.F_sleeve"][m] @ e
    u = result["template.u_sleeve"][m] @ e
    W = result["contact.W_sleeve"][m]
    W = W - W[0]
    W_dyn = W - F[0] * (u - u[0])
    _, impulse = B.transfer_in_period(result, period)
    return {"period": float(min(period, t[m][-1])), "work": float(W[-1]), "work_dynamic": float(W_dyn[-1]),
            "work_max": float(np.max(W)), "impulse": impulse}


def scaling_exponent(K: list[float], y: list[float]) -> float:
    """Slope of log|y| against log K (1: linear in the stiffness, as the thesis found)."""
    return float(np.polyfit(np.log(K), np.log(np.abs(y)), 1)[0])


def table_5_1(results: dict[float, Result]) -> tuple[list[dict[str, float]], str]:
    rows = []
    for K, r in sorted(results.items()):
        T1 = float(B.lateral_period(float(B._param(r, "pile", "penetration", 40.0)), K)[0])
        row = {"K": K, "T1": T1, **transfer(r, T1)}
        thesis = B.THESIS_TABLE_5_1.get(K)
        row["thesis_work"], row["thesis_impulse"] = thesis if thesis else (math.nan, math.nan)
        rows.append(row)
    lines = ["Table 5.1: work and impulse passed to the sleeve during the first lateral period of the pile (40 m)",
             f"{'K [GN/m]':>9s} {'T1 [s]':>7s} {'run to [s]':>10s} {'W [J]':>10s} {'W dyn [J]':>10s} {'W max [J]':>10s} "
             f"{'impulse [N s]':>13s} | {'thesis W [J]':>12s} {'thesis I [N s]':>14s}"]
    for row in rows:
        lines.append(f"{row['K'] / 1e9:9.3g} {row['T1']:7.3f} {row['period']:10.3f} {row['work']:10.3g} "
                     f"{row['work_dynamic']:10.3g} {row['work_max']:10.3g} {row['impulse']:13.4g} | "
                     f"{row['thesis_work']:12.3g} {row['thesis_impulse']:14.4g}")
    if len(rows) >= 2:
        Ks = [r["K"] for r in rows]
        lines.append(f"scaling with K (log-log slope; 1 = linear): impulse {scaling_exponent(Ks, [r['impulse'] for r in rows]):.2f}, "
                     f"max work {scaling_exponent(Ks, [r['work_max'] for r in rows]):.2f}; thesis: impulse "
                     f"{scaling_exponent(list(B.THESIS_TABLE_5_1), [v[1] for v in B.THESIS_TABLE_5_1.values()]):.2f}, "
                     f"work {scaling_exponent(list(B.THESIS_TABLE_5_1), [v[0] for v in B.THESIS_TABLE_5_1.values()]):.2f}")
    return rows, "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=("table", "penetration"))
    ap.add_argument("--out", default="out", help="directory for results, figures and tables (default out/)")
    ap.add_argument("--stop", type=float, default=None, help="simulated time per run, s (table: default the first lateral period)")
    ap.add_argument("--K", type=float, default=B.STIFFNESS_CASES["shell"], help="penetration: interaction stiffness, N/m")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    progress = not args.no_progress
    if args.what == "table":
        results = {}
        for K in B.THESIS_TABLE_5_1:
            stop = args.stop if args.stop is not None else round(float(B.lateral_period(40.0, K)[0]) + 0.005, 3)
            results[K] = run_case(out, stop, progress, K=K)
        rows, text = table_5_1(results)
        print(text)
        (out / "britannia_table_5_1.txt").write_text(text + "\n")
        with (out / "britannia_table_5_1.csv").open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        print(f"wrote {out / 'britannia_table_5_1.txt'} and .csv")
    else:
        stop = args.stop if args.stop is not None else B.SCENARIO.stop()
        results = {p: run_case(out, stop, progress, penetration=p, K=args.K) for p in (40.0, 50.5)}
        path = B.penetration_figure(results, out / "britannia_penetration.png")
        for p, r in results.items():
            u = r["template.u_sleeve"] @ B._horizontal(r)
            print(f"{p:g} m: sleeve horizontal displacement from static, peak {np.max(np.abs(u - u[0])) * 1e6:.3g} µm")
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
