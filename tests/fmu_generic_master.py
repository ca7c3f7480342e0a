"""A generic FMI 2 / FMI 3 co-simulation master on fmpy, knowing nothing of pilecosim.

What other tools do (OMSimulator, libcosim): every FMU is instantiated, initialisation
mode is entered for all, the connections are exchanged a few times (any order), then
initialisation mode is exited for all together; in step mode the outputs read after a
step are the inputs of the next (``order=None``, libcosim's scheme), or, with ``order``,
the connections are exchanged at each communication point in that order before the step
(what a master that sorts direct feedthrough does).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np


class GenericMaster:
    """``fmus``: name -> FMU path (all FMI 2 or all FMI 3); ``connections``: (src, out, dst, in)."""

    def __init__(self, fmus: dict[str, Path], connections: Sequence[tuple[str, str, str, str]]):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        self.slaves = {}
        self.vr: dict[str, dict[str, int]] = {}
        for name, path in fmus.items():
            md = read_model_description(str(path))
            self.v3 = md.fmiVersion.startswith("3")
            self.vr[name] = {v.name: v.valueReference for v in md.modelVariables}
            kw = dict(unzipDirectory=extract(str(path)), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
            slave = FMU3Slave(guid=getattr(md, "instantiationToken", None) or md.guid, **kw) if self.v3 else FMU2Slave(guid=md.guid, **kw)
            slave.instantiate()
            if not self.v3:
                slave.setupExperiment(startTime=0.0)
            self.slaves[name] = slave
        self.connections = list(connections)

    def get(self, name: str, var: str) -> float:
        slave = self.slaves[name]
        return (slave.getFloat64 if self.v3 else slave.getReal)([self.vr[name][var]])[0]

    def put(self, name: str, var: str, value: float) -> None:
        slave = self.slaves[name]
        (slave.setFloat64 if self.v3 else slave.setReal)([self.vr[name][var]], [value])

    def exchange(self, connections: Sequence[tuple[str, str, str, str]] | None = None) -> None:
        for src, out, dst, inp in connections if connections is not None else self.connections:
            self.put(dst, inp, self.get(src, out))

    def initialise(self, sweeps: int = 3) -> None:
        for slave in self.slaves.values():
            slave.enterInitializationMode(**({"startTime": 0.0} if self.v3 else {}))
        for _ in range(sweeps):
            self.exchange()
        for slave in self.slaves.values():
            slave.exitInitializationMode()

    def run(self, n_steps: int, h: float, record: Sequence[tuple[str, str]],
            order: Sequence[tuple[str, str, str, str]] | None = None) -> dict[str, np.ndarray]:
        """Rows at t = n h, n = 0..n_steps (time from the step counter).

        ``order=None``: outputs are read right after each step (and after initialisation),
        recorded, and set as the next step's inputs.  Otherwise the connections are
        exchanged in ``order`` at each communication point, then recorded, then stepped.
        """
        def read() -> list[float]:
            return [self.get(c, v) for c, v in record]

        rows = []
        if order is None:
            outs = {(s, o): self.get(s, o) for s, o, _, _ in self.connections}
            rows.append(read())
        for n in range(n_steps + (order is not None)):
            if order is None:
                for src, out, dst, inp in self.connections:
                    self.put(dst, inp, outs[src, out])
            else:
                self.exchange(order)
                rows.append(read())
                if n == n_steps:
                    break
            for slave in self.slaves.values():
                slave.doStep(currentCommunicationPoint=n * h, communicationStepSize=h)
            if order is None:
                outs = {(s, o): self.get(s, o) for s, o, _, _ in self.connections}
                rows.append(read())
        data = np.array(rows)
        return {f"{c}.{v}": data[:, i] for i, (c, v) in enumerate(record)}

    def terminate(self) -> None:
        for slave in self.slaves.values():
            slave.terminate()
            slave.freeInstance()
