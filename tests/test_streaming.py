"""Streaming, crash-safe results: the HDF5 recorder, lazy loading, atomic saves, kill -9."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

h5py = pytest.importorskip("h5py")

from cosim.recorders import HDF5Recorder  # noqa: E402
from cosim.result import INCOMPLETE, Result  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
H = 1e-3


def _two_mass():
    from scenarios.two_mass import build

    return build()


def test_streamed_file_equals_the_in_memory_result_bit_for_bit(tmp_path):
    memory = _two_mass().run(2.0, H, record=["a.*", "b.*", "spring.*"], progress=False)
    streamed = _two_mass().run(2.0, H, record=["a.*", "b.*", "spring.*"], progress=False,
                               output=str(tmp_path / "r.h5"))
    assert list(streamed) == list(memory) and streamed.status == "completed"
    assert np.array_equal(streamed.time, memory.time)
    for name in memory:
        assert streamed[name].dtype == memory[name].dtype
        assert np.array_equal(streamed[name], memory[name]), name
    assert streamed.units == memory.units and streamed.metadata["parameters"] == memory.metadata["parameters"]


def test_load_is_lazy_and_the_file_is_what_other_tools_read(tmp_path):
    _two_mass().run(0.1, H, progress=False, output=str(tmp_path / "r.h5"))
    r = Result.load(tmp_path / "r.h5")
    assert r._data.cache == {}  # nothing read yet
    assert r["a.x"][0] == 0.1 and list(r._data.cache) == ["a.x"]
    with h5py.File(tmp_path / "r.h5", "r") as f:  # plain HDF5: datasets with units, attributes
        assert f.attrs["complete"] and f.attrs["status"] == "completed" and f.attrs["rows"] == 101
        assert f["series"]["spring.F_a"].attrs["unit"] == "N" and f["time"].shape == (101,)


def test_memory_is_bounded_by_the_chunk_not_the_run_length(tmp_path):
    sizes = []
    for stop in (1.0, 20.0):
        rec = HDF5Recorder(tmp_path / f"r{stop}.h5", chunk_rows=256)
        _two_mass().run(stop, H, progress=False, observers=[rec])
        sizes.append((rec.s_buf.nbytes, rec.flushed))
    assert sizes[0][0] == sizes[1][0] == 256 * 7 * 8  # one chunk of 7 scalar ports
    assert sizes[1][1] == 20001 and Result.load(tmp_path / "r20.0.h5")["a.x"].shape == (20001,)


def test_new_run_replaces_a_previous_completed_file_at_its_start(tmp_path):
    out = tmp_path / "r.h5"
    _two_mass().run(0.01, H, progress=False, output=str(out))

    from cosim.observers import Observer

    class Peek(Observer):
        def on_step(self, n, t):
            if n == 2:  # mid-run, the file on disk is the new run's, marked running
                with h5py.File(out, "r") as f:
                    seen.append((bool(f.attrs["complete"]), str(f.attrs["status"])))

    seen: list = []
    _two_mass().run(0.01, H, progress=False, observers=[Peek()], output=str(out))
    assert seen == [(False, "running")]
    r = Result.load(out)
    assert r.status == "completed" and len(r.time) == 11


def test_non_finite_value_ends_the_run_and_the_rows_before_it_are_on_disk(tmp_path):
    from cosim.errors import ComponentError

    system = _two_mass()
    system.set_parameter("a.m", 1e-6)  # omega h >> 2: blows up to inf within a few hundred steps
    with pytest.raises(ComponentError, match="non-finite value") as info:
        system.run(2.0, H, progress=False, output=str(tmp_path / "r.h5"))
    r = Result.load(tmp_path / "r.h5")
    assert r.status == "failed" and len(r.time) == len(info.value.result.time) > 10
    assert np.isfinite(r["a.x"]).all()


CHILD = textwrap.dedent("""
    import sys
    sys.path.insert(0, {root!r})
    from cosim.recorders import HDF5Recorder
    from scenarios.two_mass import build

    class Loud(HDF5Recorder):
        def flush(self):
            super().flush()
            print(self.flushed, flush=True)  # rows on disk, told to the parent

    import cosim.master
    cosim.master.HDF5Recorder = lambda path, *a, **k: Loud(path, *a, chunk_rows=500, **k)
    build().run(1e5, 1e-3, progress=False, output={out!r})
""")


def test_kill_9_mid_run_leaves_a_loadable_file_with_every_flushed_row(tmp_path):
    out = tmp_path / "killed.h5"
    proc = subprocess.Popen([sys.executable, "-c", CHILD.format(root=str(ROOT), out=str(out))],
                            stdout=subprocess.PIPE, text=True)
    told = 0
    deadline = time.monotonic() + 60
    target = random.Random(10).randint(20, 60)  # a seeded "random" moment: after this many chunks
    try:
        while told < target * 500 and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            told = int(line)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait(10)
    assert proc.returncode == -signal.SIGKILL and told >= target * 500
    r = Result.load(out)
    assert r.status == INCOMPLETE and r.metadata["rows_flushed"] >= told
    n = len(r.time)
    assert n == r.metadata["rows_flushed"] and n % 500 == 0
    assert np.array_equal(r.time, np.arange(n) * 1e-3)  # t = n h from the counter
    reference = _two_mass().run((n - 1) * 1e-3, 1e-3, progress=False)
    for name in reference:  # every flushed row is the row a complete run computes
        assert np.array_equal(r[name], reference[name]), name


SAVER = textwrap.dedent("""
    import os, signal, sys
    import numpy as np
    sys.path.insert(0, {root!r})
    from cosim.result import Result

    if {before_rename!r}:  # killed at the last moment: everything written aside, not renamed
        os.replace = lambda *a: os.kill(os.getpid(), signal.SIGKILL)
    rng = np.random.default_rng(0)
    big = Result(np.arange(3_000_000) * 1e-3, {{f"c.p{{i}}": rng.standard_normal(3_000_000) for i in range(4)}},
                 metadata={{"status": "completed", "which": "new"}})
    print("ready", flush=True)
    big.save({out!r})
    print("saved", flush=True)
""")


@pytest.mark.parametrize("suffix,before_rename", [(".npz", False), (".npz", True), (".h5", True)])
def test_kill_during_a_save_leaves_the_previous_file(tmp_path, suffix, before_rename):
    out = tmp_path / f"r{suffix}"
    Result(np.arange(5.0), {"c.x": np.ones(5)}, metadata={"status": "completed", "which": "old"}).save(out)
    code = SAVER.format(root=str(ROOT), out=str(out), before_rename=before_rename)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        if not before_rename:  # a seeded moment inside the compressed save (it takes seconds)
            time.sleep(random.Random(11).uniform(0.05, 0.3))
            os.kill(proc.pid, signal.SIGKILL)
        assert proc.wait(60) == -signal.SIGKILL and proc.stdout.read() == ""  # killed, never "saved"
    finally:
        proc.kill()
        proc.wait(10)
    r = Result.load(out)
    assert r.metadata["which"] == "old" and np.array_equal(r["c.x"], np.ones(5))
