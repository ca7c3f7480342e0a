"""The exported slave as a Python object (no FMU, no C wrapper): the FMI call semantics.

DashpotPile settles in initialise(): ``w_head = w0 + F_head / k``.  Until the first step,
every change of the input must redo that; after it, inputs are ordinary step inputs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from components.testing_parts import DashpotPile
from cosim.component import component
from cosim.fmi.export import port_spec
from cosim.fmi.slave_fmi2 import Fmi2CosimSlave
from cosim.fmi.slave_fmi3 import Fmi3CosimSlave

K, W0, Z = 2.0e6, 0.01, 3.0e6


@component
class NoStateDashpot(DashpotPile):
    """A component that cannot save its state: re-settling constructs it again."""

    def get_state(self) -> Any:
        raise NotImplementedError("no state")


def _slave(base: type, cls: type, tmp_path: Path) -> Any:
    spec = port_spec(cls, cls(k=K, w0=W0, Z=Z))
    slave_cls = type("Slave", (base,), {"SPEC": spec})
    slave = slave_cls(instance_name="dut", resources=str(tmp_path))
    names = {p["name"]: i for i, p in enumerate(spec["ports"])}  # scalars: vr = port index
    return slave, names


@pytest.mark.parametrize("cls", [DashpotPile, NoStateDashpot])
@pytest.mark.parametrize("base", [Fmi2CosimSlave, Fmi3CosimSlave])
def test_initial_unknowns_follow_inputs_until_the_first_step(base: type, cls: type, tmp_path: Path) -> None:
    s, vr = _slave(base, cls, tmp_path)
    get = s.get_real if base is Fmi2CosimSlave else s.get_float64
    put = s.set_real if base is Fmi2CosimSlave else s.set_float64
    if base is Fmi2CosimSlave:
        s.setup_experiment(0.0)
    s.enter_initialization_mode()
    put([vr["F_head"]], [1000.0])
    assert get([vr["w_head"]]) == [W0 + 1000.0 / K]
    put([vr["F_head"]], [3000.0])  # the master iterates: settle again
    w = W0 + 3000.0 / K
    assert get([vr["w_head"], vr["v_head"]]) == [w, (3000.0 - K * (w - W0)) / Z]  # at rest, to round-off
    s.exit_initialization_mode()
    put([vr["F_head"]], [5000.0])  # still before the first step
    assert get([vr["w_head"]]) == [W0 + 5000.0 / K]
    if cls is NoStateDashpot:
        with pytest.raises(NotImplementedError):
            s._get_fmu_state()  # getFMUstate fails for it (FMI Error), the run does not
        state = None
    else:
        state = s._get_fmu_state()
    s.do_step(0.0, 1e-3)
    put([vr["F_head"]], [0.0])  # a step input now: no settling, v_head feeds through
    w1 = W0 + 5000.0 / K
    assert get([vr["w_head"], vr["v_head"]]) == [w1, (0.0 - K * (w1 - W0)) / Z]
    if state is not None:
        s._set_fmu_state(state)
        assert get([vr["w_head"], vr["F_head"]]) == [W0 + 5000.0 / K, 5000.0]
    s.terminate()


def test_parameters_set_before_initialisation_reach_the_component(tmp_path: Path) -> None:
    s, vr = _slave(Fmi2CosimSlave, DashpotPile, tmp_path)
    s.set_real([vr["k"]], [4.0e6])
    s.setup_experiment(0.0)
    s.enter_initialization_mode()
    s.set_real([vr["F_head"]], [1000.0])
    s.exit_initialization_mode()
    assert s.get_real([vr["w_head"]]) == [W0 + 1000.0 / 4.0e6]
