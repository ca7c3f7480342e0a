"""A pile FMU in a host that accumulates its time grid in floating point.

fmpy, libcosim and OMSimulator advance ``t += h`` and pass ``doStep(t, t_next - t)``: step
sizes that differ from h (and from each other) in the last bits.  The pile's integrators
cache their factorisation per step size within a relative tolerance
(:class:`structural.stepcache.StepCache`), so such a host must cost no more
factorisations than a native run at the exact step.  The count is read from the FMU
through a local port of a test subclass (:class:`CountingPile`, same results as the pile).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from components.pile import Pile
from cosim import component, export_fmu
from cosim.fmi.model import read_model
from cosim.ports import local_port

H, N_STEPS, F_HEAD = 1e-5, 300, 2.0e6


@component
class CountingPile(Pile):
    """The pile, with its integrators' factorisation count as a local (recordable) port."""

    factorisations: int = local_port(0, type="Integer", description="factorisations of M + h/2 C so far")

    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        self._count()

    def do_step(self, t: float, h: float) -> None:
        super().do_step(t, h)
        self._count()

    def _count(self) -> None:
        self.factorisations = self.model.axial.factorisations + self.model.lateral.factorisations


def host_grid(n: int, h: float, kind: str) -> list[tuple[float, float]]:
    """(t, step) as a host passes them: ``summed`` (t += h, step = t_next - t) or
    ``counted`` (t_n = n h, step = t_{n+1} - t_n, the issue's (n+1)h - nh)."""
    out, t = [], 0.0
    for i in range(n):
        t_next = t + h if kind == "summed" else (i + 1) * h
        out.append((t, t_next - t))
        t = t_next
    return out


@pytest.fixture(scope="module")
def pile_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return export_fmu(CountingPile, tmp_path_factory.mktemp("grid") / "counting_pile.fmu", 2)


def run_fmpy(path: Path, grid: list[tuple[float, float]]) -> tuple[int, float]:
    """Plain fmpy host: (factorisations, w_head at the end)."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    md = read_model(path)
    vr = {v.name: v.value_reference for v in md.variables}
    unzip = extract(str(path))
    slave = FMU2Slave(guid=md.token, unzipDirectory=unzip, modelIdentifier=md.model_identifier, instanceName="pile")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setReal([vr["F_head"]], [F_HEAD])
        slave.exitInitializationMode()
        for t, step in grid:
            slave.doStep(t, step)
        count = slave.getInteger([vr["factorisations"]])[0]
        w = slave.getReal([vr["w_head"]])[0]
        slave.terminate()
    finally:
        slave.freeInstance()
    return count, w


def run_native(grid: list[tuple[float, float]]) -> tuple[int, float]:
    pile = CountingPile()
    pile.setup(0.0)
    pile.F_head = F_HEAD
    pile.initialise()
    for t, step in grid:
        pile.do_step(t, step)
    return pile.factorisations, pile.w_head


def _changes(grid: list[tuple[float, float]]) -> int:
    return sum(1 for (_, a), (_, b) in zip(grid, grid[1:]) if a != b)


@pytest.mark.parametrize("kind", ["summed", "counted"])
def test_host_grid_steps_differ_in_the_last_bits(kind: str) -> None:
    grid = host_grid(N_STEPS, H, kind)
    assert _changes(grid) >= 5 and max(abs(s - H) for _, s in grid) / H < 1e-9


@pytest.mark.parametrize("kind", ["summed", "counted"])
def test_pile_fmu_on_a_host_grid_factorises_as_a_native_run(pile_fmu: Path, kind: str) -> None:
    exact = [(n * H, H) for n in range(N_STEPS)]
    native_count, native_w = run_native(exact)
    fmu_count, fmu_w = run_fmpy(pile_fmu, host_grid(N_STEPS, H, kind))
    # one factorisation per integrator (axial, lateral), whatever the ulps of the steps
    assert native_count == 2
    assert fmu_count == native_count
    # the steps that differ by round-off give the same answer to round-off
    assert abs(fmu_w - native_w) <= 1e-9 * abs(native_w)


def test_without_the_tolerance_the_host_grid_refactorises(monkeypatch: pytest.MonkeyPatch) -> None:
    # the check above can fail: an exact-match cache (rtol = 0) of one entry refactorises
    # both integrators at every change of the step's last bits
    import structural.stepcache as stepcache

    init = stepcache.StepCache.__init__

    def exact_only(self, build, rtol=0.0, size=1):  # type: ignore[no-untyped-def]
        init(self, build, rtol=0.0, size=size)

    monkeypatch.setattr(stepcache.StepCache, "__init__", exact_only)
    grid = host_grid(N_STEPS, H, "counted")
    count, _ = run_native(grid)
    print(f"exact-match cache: {count} factorisations over {N_STEPS} steps ({_changes(grid)} step changes)")
    assert _changes(grid) > 50 and count == 2 * (_changes(grid) + 1)
