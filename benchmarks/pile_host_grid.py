"""The pile as an FMU in a plain fmpy host, against the native pile, per step.

The host passes ``doStep(t_n, t_{n+1} - t_n)`` with t_n = n h (what fmpy, libcosim and
OMSimulator do: steps that differ in their last bits).  Before the step-size tolerance of
the pile's factorisation cache this cost about 93 refactorisations per 300 steps (1,190 us
per step in fmpy against 221 native).  Printed: us per step for the native pile (exact h)
and for the FMI 2 FMU on the host grid (doStep + one setReal of F_head + one getReal of
w_head, as a host exchanging one connection), best of 3 interleaved runs, and the ratio.

Run:  python benchmarks/pile_host_grid.py [--steps N]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

H, F_HEAD = 1e-5, 2.0e6


def native(n_steps: int) -> float:
    from components.pile import Pile

    pile = Pile()
    pile.setup(0.0)
    pile.F_head = F_HEAD
    pile.initialise()
    t0 = time.perf_counter()
    for n in range(n_steps):
        pile.F_head = F_HEAD
        pile.do_step(n * H, H)
        _ = pile.w_head
    return (time.perf_counter() - t0) / n_steps


def fmpy_host(fmu: Path, n_steps: int) -> float:
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    from cosim.fmi.model import read_model

    md = read_model(fmu)
    vr = {v.name: v.value_reference for v in md.variables}
    slave = FMU2Slave(guid=md.token, unzipDirectory=extract(str(fmu)), modelIdentifier=md.model_identifier,
                      instanceName="pile")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setReal([vr["F_head"]], [F_HEAD])
        slave.exitInitializationMode()
        f_vr, w_vr = [vr["F_head"]], [vr["w_head"]]
        t0 = time.perf_counter()
        for n in range(n_steps):
            slave.setReal(f_vr, [F_HEAD])
            slave.doStep(n * H, (n + 1) * H - n * H)
            slave.getReal(w_vr)
        elapsed = time.perf_counter() - t0
        slave.terminate()
    finally:
        slave.freeInstance()
    return elapsed / n_steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=300)
    args = ap.parse_args()
    from components.pile import Pile
    from cosim import export_fmu

    with tempfile.TemporaryDirectory() as tmp:
        fmu = export_fmu(Pile, Path(tmp) / "pile.fmu", 2)
        nat, host = [], []
        for _ in range(3):
            nat.append(native(args.steps))
            host.append(fmpy_host(fmu, args.steps))
    n, f = min(nat) * 1e6, min(host) * 1e6
    print(f"pile, {args.steps} steps of h = {H:g} s (host grid t_n = n h, step = t_(n+1) - t_n)")
    print(f"    native pile          {n:8.1f} us per step")
    print(f"    FMI 2 FMU in fmpy    {f:8.1f} us per step")
    print(f"    ratio FMU / native   {f / n:8.2f}")


if __name__ == "__main__":
    main()
