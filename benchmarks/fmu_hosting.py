"""Cost of hosting a pythonfmu-exported component under our master vs. a raw fmpy loop.

The same FMI 2 FMU (the exported ``Mass``) is driven in the same process twice:

* **master**: a :class:`~cosim.system.System` with the FMU (via
  :class:`~cosim.fmi.component.FMUComponent`) and a native ``SpringDamper`` whose free end is fixed,
  so F = k (0 - x) + c (0 - v) closes the loop; the mass position is recorded every step;
* **raw**: fmpy's ``FMU2Slave`` called by hand, ``setReal([F]) / doStep / getReal([x, v])``
  per step, with the same force arithmetic in Python and the position appended to a list.

Both produce identical trajectories (checked); the ratio master/raw of the wall time per
step (exitInitializationMode + step loop in both; set-up and terminate excluded; best of
3 interleaved runs) is the hosting overhead.  Target: within 1.5x.  Run ``python benchmarks/fmu_hosting.py``.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

K, C, M, X0, H = 50.0, 0.3, 2.0, 0.1, 1e-3


def _master(fmu: Path, n_steps: int) -> tuple[float, np.ndarray]:
    from components.oscillator import SpringDamper
    from cosim import System
    from cosim.fmi import FMUComponent

    system = System("fmu_hosting")
    system.add("mass", FMUComponent(fmu))
    system.add("spring", SpringDamper(k=K, c=C))
    system.connect("mass.x", "spring.x_a")
    system.connect("mass.v", "spring.v_a")
    system.connect("spring.F_a", "mass.F")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # spring.x_b/v_b stay at 0 on purpose
        result = system.run(n_steps * H, H, record=["mass.x"], progress=False)
    # the master's own clock: initialise + step loop (set-up, extraction, terminate excluded)
    return float(result.metadata["wall_time"]), np.asarray(result["mass.x"])


def _raw(fmu: Path, n_steps: int) -> tuple[float, np.ndarray]:
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(fmu))
    try:
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName="mass")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        t0 = time.perf_counter()
        slave.exitInitializationMode()
        vr_f, vr_xv = [vr["F"]], [vr["x"], vr["v"]]
        xs = []
        x, v = slave.getReal(vr_xv)
        for n in range(n_steps):
            xs.append(x)
            f = K * (0.0 - x) + C * (0.0 - v)
            slave.setReal(vr_f, [f])
            slave.doStep(n * H, H)
            x, v = slave.getReal(vr_xv)
        xs.append(x)
        elapsed = time.perf_counter() - t0
        slave.terminate()
        slave.freeInstance()
        return elapsed, np.array(xs)
    finally:
        shutil.rmtree(unzip, ignore_errors=True)


def fmu_hosting(n_steps: int = 20000) -> dict[str, Any]:
    """Time both arms (best of 3 each, interleaved); return per-step costs and their ratio."""
    from components.oscillator import Mass
    from cosim.fmi import export_fmu

    with tempfile.TemporaryDirectory(prefix="fmu_hosting_") as tmp:
        fmu = export_fmu(Mass, Path(tmp) / "mass.fmu", 2, {"m": M, "x0": X0})
        _raw(fmu, 200), _master(fmu, 200)  # warm up (imports, first dlopen)
        raw_times, master_times = [], []
        for _ in range(3):
            t_raw, x_raw = _raw(fmu, n_steps)
            t_master, x_master = _master(fmu, n_steps)
            raw_times.append(t_raw)
            master_times.append(t_master)
        same = bool(np.array_equal(x_raw, x_master))
    raw = min(raw_times) / n_steps
    master = min(master_times) / n_steps
    return {
        "n_steps": n_steps,
        "raw_us_per_step": raw * 1e6,
        "master_us_per_step": master * 1e6,
        "ratio": master / raw,
        "target": 1.5,
        "same_trajectory": same,
    }


if __name__ == "__main__":
    out = fmu_hosting()
    print(f"raw fmpy loop   : {out['raw_us_per_step']:8.2f} us/step")
    print(f"cosim master    : {out['master_us_per_step']:8.2f} us/step")
    print(f"ratio           : {out['ratio']:8.3f}  (target <= {out['target']})")
    print(f"same trajectory : {out['same_trajectory']}")
