"""``template show`` and ``template modes`` through their own ``register`` (plugin entry)."""

from __future__ import annotations

import argparse

import numpy as np

from components.template_cli import register
from structural.template_model import TemplateModel, load_template


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="cosim")
    register(p.add_subparsers(dest="command", required=True))
    return p


def test_template_modes_prints_the_model_frequencies(capsys) -> None:
    args = _parser().parse_args(["template", "modes", "-n", "5"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "f [Hz]" in out and "period [ms]" in out
    rows = [line.split() for line in out.splitlines()[2:]]
    printed = np.array([float(r[1]) for r in rows])
    ref = TemplateModel(load_template(), reduction="none").natural_frequencies(5)
    np.testing.assert_allclose(printed, ref, rtol=1e-4)


def test_template_show_writes_the_pngs(tmp_path) -> None:
    args = _parser().parse_args(["template", "show", "--out", str(tmp_path), "--modes", "2"])
    assert args.func(args) == 0
    for name in ("template_top.png", "template_modes.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_template_cli_reports_a_bad_file(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[material]\nE = -1.0\n")
    args = _parser().parse_args(["template", "modes", str(bad)])
    assert args.func(args) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "[material]" in err
