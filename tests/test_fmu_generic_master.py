"""The single blow's hammer and pile FMUs (FMI 2 and 3) under a generic fmpy master.

The master knows nothing of our initialisation order: it enters initialisation for both
FMUs, exchanges the connections (the hammer's inputs first, the opposite of the native
order) and exits initialisation for both together, as OMSimulator and libcosim do.  The
exported FMUs redo static settling whenever an input changes before the first step, so
the initial state is the native one.  In step mode:

* exchanging at each communication point in dependency order (pile states -> hammer,
  hammer's direct-feedthrough force -> pile) reproduces the native run;
* reading outputs after the step (libcosim) feeds the hammer's F_head, which depends
  directly on the pile head's displacement through the 57.8 GN/m anvil spring, with the
  previous step's displacement: a lag whose error falls with the step size (measured
  numbers in docs/fmi.md).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmu_generic_master import GenericMaster

from components.hammer_pile import HAMMER_TO_PILE, PILE_TO_HAMMER
from cosim import export_fmu
from scenarios.single_blow import build

pytestmark = pytest.mark.filterwarnings("ignore::cosim.system.UnconnectedInputWarning")

RECORD = [("hammer", "F_head"), ("hammer", "Q_head_x"), ("hammer", "E_pot"), ("hammer", "E_strain"),
          ("pile", "w_head"), ("pile", "v_head"), ("pile", "N_head")]
CONNECTIONS = [("hammer", o, "pile", i) for o, i in HAMMER_TO_PILE] + [("pile", o, "hammer", i) for o, i in PILE_TO_HAMMER]
ORDERED = [c for c in CONNECTIONS if c[0] == "pile"] + [c for c in CONNECTIONS if c[0] == "hammer"]
DURATION = 3e-3  # impact and the peak force (at 1.3 ms)


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def fmus(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp(f"single_blow_fmi{request.param}")
    system = build()
    return {name: export_fmu(system[name], d / f"{name}.fmu", request.param) for name in ("hammer", "pile")}


def _native(h: float) -> dict[str, np.ndarray]:
    n = int(round(DURATION / h))
    r = build().run(n * h, h, record=[f"{c}.{v}" for c, v in RECORD], progress=False)
    return {f"{c}.{v}": np.asarray(r[f"{c}.{v}"]) for c, v in RECORD}


def _generic(fmus: dict[str, Path], h: float, ordered: bool) -> dict[str, np.ndarray]:
    master = GenericMaster(fmus, CONNECTIONS[::-1])  # the hammer's inputs first
    master.initialise()
    try:
        return master.run(int(round(DURATION / h)), h, RECORD, order=ORDERED if ordered else None)
    finally:
        master.terminate()


def _rel(got: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(got - ref)) / np.max(np.abs(ref)))


@pytest.fixture(scope="module")
def native_10us() -> dict[str, np.ndarray]:
    return _native(1e-5)


def test_initialisation_together_gives_the_native_initial_state(fmus: dict, native_10us: dict) -> None:
    got = _generic(fmus, 1e-5, ordered=False)
    for name, ref in native_10us.items():
        assert abs(got[name][0] - ref[0]) <= 1e-9 * np.max(np.abs(ref)), name
    # the pile did settle under the hammer's weight (about a millimetre), not stay at 0
    assert native_10us["pile.w_head"][0] > 5e-4


def test_feedthrough_in_dependency_order_reproduces_native(fmus: dict, native_10us: dict) -> None:
    got = _generic(fmus, 1e-5, ordered=True)
    for name, ref in native_10us.items():
        assert _rel(got[name], ref) <= 1e-9, name


def test_outputs_read_after_the_step_lag_by_one_step(fmus: dict, native_10us: dict) -> None:
    """The error of the libcosim scheme is that of a one-step lag: it falls with h (fitted
    log-log slope over h = 10, 5, 2.5 us at least first order) and vanishes only as h -> 0."""
    hs = [1e-5, 5e-6, 2.5e-6]
    errors = []
    for h in hs:
        ref = native_10us if h == 1e-5 else _native(h)
        got = _generic(fmus, h, ordered=False)
        errors.append(_rel(got["hammer.F_head"], ref["hammer.F_head"]))
    slope = np.polyfit(np.log(hs), np.log(errors), 1)[0]
    assert errors[0] > 0.05  # at the scenario's step the lag is not negligible (docs/fmi.md)
    assert slope >= 0.9, (errors, slope)
