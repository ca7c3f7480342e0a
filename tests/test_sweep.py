"""Parameter sweeps in this process (no Dask): cases, files, failures, resume, command line.

The serial sweep is the reference the Dask tests (test_sweep_dask.py) compare against; here
it is itself checked against plain runs of the scenario.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from cosim.cli import build_parser, main
from cosim.errors import ParameterError
from cosim.result import Result
from cosim.sweep import expand_cases, parse_param_lists, read_cases_csv, sweep
from scenarios.two_mass import SCENARIO as TWO_MASS
from sweep_parts import DISARM
from sweep_parts import SCENARIO as FAULTY

ROOT = Path(__file__).resolve().parents[1]


def assert_same_result(a: Result, b: Result) -> None:
    assert list(a) == list(b)
    np.testing.assert_array_equal(a.time, b.time)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_grid_is_the_cartesian_product_with_units_from_names():
    cases, units = expand_cases({"spring.k [N/m]": [50.0, 100.0, 200.0], "m_b": [1.0, 2.0]})
    assert cases == [{"spring.k": k, "m_b": m} for k in (50.0, 100.0, 200.0) for m in (1.0, 2.0)]
    assert units == {"spring.k": "N/m"}


def test_csv_cases_parse_literals_units_and_comments(tmp_path):
    path = tmp_path / "cases.csv"
    path.write_text("# soft and stiff interfaces\ncontact.K [N/m],penetration [m],label,monolithic\n"
                    "0.21e9,40,soft,False\n\n21e9,50.5,'stiff',true\n")
    cases, units = read_cases_csv(path)
    assert cases == [{"contact.K": 0.21e9, "penetration": 40, "label": "soft", "monolithic": False},
                     {"contact.K": 21e9, "penetration": 50.5, "label": "stiff", "monolithic": True}]
    assert units == {"contact.K": "N/m", "penetration": "m"}
    (tmp_path / "bad.csv").write_text("spring.k,m_b\n50,1\n100\n")
    with pytest.raises(ParameterError, match=r"bad.csv.*row 3: 1 values for 2 columns \(spring.k, m_b\)"):
        read_cases_csv(tmp_path / "bad.csv")


def test_cli_parses_param_lists_and_csv():
    args = build_parser().parse_args(["sweep", "britannia", "-p", "contact.K=0.21e9,2.1e9,21e9",
                                      "-p", "penetration=40,50.5", "--workers", "3", "-o", "out/s"])
    assert (args.scenario, args.workers, args.scheduler, args.serial, args.output, args.format) == \
        ("britannia", 3, None, False, "out/s", "npz")
    assert parse_param_lists(args.param) == {"contact.K": [0.21e9, 2.1e9, 21e9], "penetration": [40, 50.5]}
    args = build_parser().parse_args(["sweep", "two_mass", "--csv", "cases.csv", "--scheduler", "tcp://10.0.0.5:8786"])
    assert (args.csv, args.scheduler, args.param) == ("cases.csv", "tcp://10.0.0.5:8786", None)
    with pytest.raises(SystemExit):  # one place to run, not two
        build_parser().parse_args(["sweep", "two_mass", "-p", "k=1,2", "--serial", "--workers", "2"])
    with pytest.raises(ParameterError, match="'spring.k' given twice"):
        parse_param_lists(["spring.k=1", "spring.k=2"])
    with pytest.raises(ParameterError, match=r"-p 'spring.k': write name=v1,v2"):
        parse_param_lists(["spring.k"])


def test_serial_sweep_reproduces_plain_runs_and_writes_its_files(tmp_path):
    summary = sweep(TWO_MASS, {"spring.k": [50.0, 200.0], "m_b [kg]": [1.0, 2.0]}, serial=True, out_dir=tmp_path,
                    stop=0.5, progress=False)
    assert [r["status"] for r in summary] == ["completed"] * 4
    for row in summary:
        system = TWO_MASS.make(m_b=row["m_b"])
        system.set_parameter("spring.k", row["spring.k"])
        direct = system.run(0.5, TWO_MASS.step, record=TWO_MASS.record)
        saved = Result.load(row["result"])
        assert_same_result(saved, direct)
        assert saved.metadata["sweep_case"]["parameters"] == {"spring.k": row["spring.k"], "m_b": row["m_b"]}
        assert row["max_error_x_a"] == float(TWO_MASS.key_numbers(direct)["max_error_x_a"])
        manifest = json.loads(Path(row["result"]).with_suffix(".json").read_text())
        assert manifest["status"] == "completed" and manifest["elapsed"] > 0 and manifest["cpu"] > 0
        # the stages' wall times are consecutive laps of the case's clock: they add up to no more
        assert set(manifest["timings"]) == {"build", "run", "key_numbers"}
        assert 0 < sum(manifest["timings"].values()) <= manifest["elapsed"]
    with (tmp_path / "summary.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 4
    assert {"spring.k [N/m]", "m_b [kg]", "elapsed [s]", "cpu [s]", "max_error_x_a [m]", "status"} <= set(table[0])
    assert [float(t["max_error_x_a [m]"]) for t in table] == [r["max_error_x_a"] for r in summary]
    assert (tmp_path / "summary.png").stat().st_size > 0
    df = summary.to_dataframe()
    assert df.attrs["units"]["spring.k"] == "N/m" and len(df) == 4


def test_bad_names_and_values_are_refused_before_any_case_runs(tmp_path):
    with pytest.raises(ParameterError, match=r"'spring.kk': spring has no parameter 'kk'.*'mb' is not an option.*did you mean m_b"):
        sweep(TWO_MASS, {"spring.kk": [1.0], "mb": [1.0]}, serial=True, out_dir=tmp_path)
    with pytest.raises(ParameterError, match=r"no case was run.*spring.k = -5.0: spring: parameter 'k' = -5.0 N/m is invalid; expected a finite value > 0"):
        sweep(TWO_MASS, {"spring.k": [50.0, -5.0]}, serial=True, out_dir=tmp_path)
    assert not list((tmp_path / "cases").glob("*"))


def test_failed_case_is_recorded_and_the_others_complete(tmp_path):
    summary = sweep(FAULTY, {"fault.fail_at": [-1, 40, -1 - 1], "k": [100.0]}, serial=True, out_dir=tmp_path,
                    progress=False)
    assert [r["status"] for r in summary] == ["completed", "failed", "completed"]
    failed = summary[1]
    assert "component 'fault' at t = 0.039 s" in failed["error"] and "fault injected at step 40" in failed["error"]
    assert failed["max_error_x_a"] is None
    partial = Result.load(failed["result"])  # what was recorded before the failure is kept
    assert partial.status == "failed" and len(partial.time) == 40
    manifest = json.loads(Path(failed["result"]).with_suffix(".json").read_text())
    assert "RuntimeError: fault injected" in manifest["traceback"]
    assert len(summary.failed) == 1


def _mtimes(summary):
    return {r["key"]: Path(r["result"]).with_suffix(".json").stat().st_mtime_ns for r in summary if r["result"]}


def test_interrupted_sweep_resumes_where_it_stopped(tmp_path, monkeypatch):
    grid = {"fault.fail_at": [-1, 30, -2, -3], "fault.mode": ["interrupt"]}
    monkeypatch.delenv(DISARM, raising=False)
    first = sweep(FAULTY, grid, serial=True, out_dir=tmp_path, progress=False)  # Ctrl-C in case 1
    assert first.interrupted
    assert [r["status"] for r in first] == ["completed", "interrupted", "pending", "pending"]
    assert first[1]["error"] == "interrupted at t = 0.029 s"
    before = _mtimes(first)
    monkeypatch.setenv(DISARM, "1")
    second = sweep(FAULTY, grid, serial=True, out_dir=tmp_path, progress=False)
    assert [r["status"] for r in second] == ["completed"] * 4 and not second.interrupted
    assert [r["skipped"] for r in second] == [True, False, False, False]
    assert _mtimes(second)[first[0]["key"]] == before[first[0]["key"]]  # case 0 was not run again
    # a removed completion marker makes that case run again, and only that one
    Path(second[2]["result"]).with_suffix(".json").unlink()
    third = sweep(FAULTY, grid, serial=True, out_dir=tmp_path, progress=False)
    assert [r["skipped"] for r in third] == [True, True, False, True]
    fresh = sweep(FAULTY, grid, serial=True, out_dir=tmp_path / "fresh", progress=False, plot=False)
    for a, b in zip(third, fresh):
        assert_same_result(Result.load(a["result"]), Result.load(b["result"]))


def test_sweep_resumes_after_its_process_was_killed(tmp_path, monkeypatch):
    """The process dies in the middle of case 1 (no handler runs): its manifest still says
    "running", so a re-run runs it again; case 0, complete, is skipped."""
    monkeypatch.delenv(DISARM, raising=False)
    grid = {"fault.fail_at": [-1, 30, -2], "fault.mode": ["exit"]}
    code = textwrap.dedent(f"""
        import sys; sys.path[:0] = [{str(ROOT)!r}, {str(ROOT / 'tests')!r}]
        from cosim.sweep import sweep
        from sweep_parts import SCENARIO
        sweep(SCENARIO, {grid!r}, serial=True, out_dir={str(tmp_path)!r}, progress=False)
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          env={k: v for k, v in os.environ.items() if k != DISARM})
    assert proc.returncode == 3, proc.stderr
    statuses = sorted(json.loads(p.read_text())["status"] for p in (tmp_path / "cases").glob("*.json"))
    assert statuses == ["completed", "running"]
    assert not (tmp_path / "summary.csv").exists()
    monkeypatch.setenv(DISARM, "1")
    summary = sweep(FAULTY, grid, serial=True, out_dir=tmp_path, progress=False, plot=False)
    assert [r["status"] for r in summary] == ["completed"] * 3
    assert [r["skipped"] for r in summary] == [True, False, False]


def test_cli_sweep_runs_serially_and_reports(tmp_path, capsys):
    code = main(["sweep", "scenarios.two_mass:SCENARIO", "-p", "spring.k=50,100", "--stop", "0.2", "--serial",
                 "-o", str(tmp_path), "--progress"])
    out, err = capsys.readouterr()
    assert code == 0, out
    assert "sweep two_mass: 100%" in err and "2/2" in err  # the bar over cases
    assert "2 of 2 cases completed" in out and "50 N/m" in out
    assert (tmp_path / "summary.csv").exists() and (tmp_path / "summary.png").exists()
    code = main(["sweep", "scenarios.two_mass:SCENARIO", "-p", "spring.k=50,100", "--stop", "0.2", "--serial",
                 "-o", str(tmp_path), "--no-progress", "--no-plot"])
    assert code == 0 and "2 of 2 cases completed (2 from an earlier run)" in capsys.readouterr().out
    assert main(["sweep", "scenarios.two_mass:SCENARIO", "--serial"]) == 2  # no cases given
