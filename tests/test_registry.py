"""The framework finds scenarios and subcommands through what an application declares.

A fake application is a ``*.dist-info`` directory put on ``sys.path`` at test time, so
importlib.metadata discovers its entry points exactly as it discovers an installed
distribution's; these tests therefore run whether or not pilecosim itself is installed.
The last tests check pilecosim's own declarations and skip only where it is not installed
(they run in CI, which pip-installs the project).
"""

from __future__ import annotations

import ast
import sys
import textwrap
from importlib import metadata
from pathlib import Path

import pytest

import cosim.scenario as scenario_mod
from cosim.cli import main
from cosim.errors import ParameterError
from cosim.scenario import default_scenario, list_scenarios, load_scenario

SCENARIO_MODULE = '''
from cosim.scenario import Scenario
from scenarios.two_mass import build

ALPHA = Scenario(name="alpha", description="first fake", build=build, stop_time=0.01, step=0.001,
                 default={alpha_default})
BETA = Scenario(name="beta", description="second fake", build=build, stop_time=0.01, step=0.001,
                default={beta_default})
NOT_A_SCENARIO = 42
'''

COMMAND_MODULE = '''
def register(subparsers):
    p = subparsers.add_parser("hello", help="say hello (test plugin)")
    p.add_argument("--name", default="world")
    p.set_defaults(func=lambda args: print(f"hello {args.name}") or 7)


def register_without_handler(subparsers):
    subparsers.add_parser("nohandler")


def register_broken(subparsers):
    raise RuntimeError("plugin cannot start")
'''


def make_app(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, entry_points: str, *, alpha_default: bool = True,
             beta_default: bool = False) -> None:
    """Declare a fake distribution 'fakeapp' with ``entry_points`` and keep only its entry points."""
    root = tmp_path / "site"
    info = root / "fakeapp-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fakeapp\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(textwrap.dedent(entry_points))
    (root / "fake_scenarios.py").write_text(SCENARIO_MODULE.format(alpha_default=alpha_default,
                                                                   beta_default=beta_default))
    (root / "fake_commands.py").write_text(COMMAND_MODULE)
    monkeypatch.syspath_prepend(str(root))
    for module in ("fake_scenarios", "fake_commands"):  # each test imports its own version
        monkeypatch.delitem(sys.modules, module, raising=False)
    real = metadata.entry_points

    # the real discovery, restricted to the fake distribution (pilecosim may be installed too)
    def only_fakeapp(**kw):  # type: ignore[no-untyped-def]
        return [ep for ep in real(**kw) if ep.dist is not None and ep.dist.name == "fakeapp"]

    monkeypatch.setattr(metadata, "entry_points", only_fakeapp)


SCENARIOS = """
    [cosim.scenarios]
    alpha = fake_scenarios:ALPHA
    beta = fake_scenarios:BETA
"""


def test_scenarios_are_found_through_entry_points(tmp_path, monkeypatch, capsys):
    make_app(tmp_path, monkeypatch, SCENARIOS)
    assert list_scenarios() == ["alpha", "beta"]
    assert load_scenario("beta").description == "second fake"
    assert default_scenario().name == "alpha"
    with pytest.raises(ParameterError, match=r"no scenario 'alpah'; did you mean alpha\?.*registered: alpha, beta"):
        load_scenario("alpah")
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "alpha            first fake  [default]" in out and "beta             second fake\n" in out
    # cosim run without a name runs the default
    assert main(["run", "--no-plot", "--no-progress", "-o", str(tmp_path / "r.npz")]) == 0
    assert "running 'alpha'" in capsys.readouterr().out


@pytest.mark.parametrize("alpha, beta, message", [
    (True, True, r"2 registered scenarios say default=True \(alpha, beta\); exactly one may be the default"),
    (False, False, r"no registered scenario says default=True; name one \(registered: alpha, beta\)"),
])
def test_exactly_one_default(tmp_path, monkeypatch, capsys, alpha, beta, message):
    make_app(tmp_path, monkeypatch, SCENARIOS, alpha_default=alpha, beta_default=beta)
    with pytest.raises(ParameterError, match=message):
        default_scenario()
    assert main(["run"]) == 2
    assert "default=True" in capsys.readouterr().err


def test_bad_declarations_are_named(tmp_path, monkeypatch):
    make_app(tmp_path, monkeypatch, """
        [cosim.scenarios]
        gamma = fake_scenarios:ALPHA
        delta = fake_scenarios:NOT_A_SCENARIO
        eps = no_such_module_xyz:S
    """)
    with pytest.raises(ParameterError, match=r"scenario 'gamma' .*'fake_scenarios:ALPHA'.* is named 'alpha'"):
        load_scenario("gamma")
    with pytest.raises(ParameterError, match=r"'delta'.* is int, not a cosim.scenario.Scenario"):
        load_scenario("delta")
    with pytest.raises(ParameterError, match=r"'eps'.*cannot be loaded: ModuleNotFoundError"):
        load_scenario("eps")
    # the default search lists the broken declarations it met
    with pytest.raises(ParameterError, match=r"(?s)no registered scenario says default=True.*'eps'"):
        default_scenario()


def test_nothing_registered_is_a_clear_error_and_specs_still_work(tmp_path, monkeypatch, capsys):
    make_app(tmp_path, monkeypatch, "[other.group]\nx = y:z\n")
    assert list_scenarios() == []
    for argv in (["run"], ["run", "two_mass"], ["list"], ["graph", "two_mass"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "not installed" in err and "module:attribute" in err and "pip install -e ." in err, err
    assert load_scenario("fake_scenarios:BETA").name == "beta"


def test_plugin_subcommand(tmp_path, monkeypatch, capsys):
    make_app(tmp_path, monkeypatch, """
        [cosim.commands]
        hello = fake_commands:register
        nohandler = fake_commands:register_without_handler
        broken = fake_commands:register_broken
    """)
    assert main(["hello", "--name", "sleeve"]) == 7  # the handler's exit code
    captured = capsys.readouterr()
    assert "hello sleeve" in captured.out
    # a broken plugin is reported and the other commands keep working
    assert "command plugin broken = 'fake_commands:register_broken' not available: RuntimeError" in captured.err
    assert main(["nohandler"]) == 2
    assert "must call set_defaults(func=...)" in capsys.readouterr().err


# ---------------------------------------------------------------- framework apart from the application
COSIM = Path(__file__).resolve().parents[1] / "cosim"


def _cosim_imports() -> dict[str, set[str]]:
    """module -> cosim modules it imports (at top level or inside functions)."""
    graph: dict[str, set[str]] = {}
    for path in COSIM.rglob("*.py"):
        rel = path.relative_to(COSIM.parent).with_suffix("")
        name = ".".join(rel.parts).removesuffix(".__init__")
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                deps.add(mod)
            elif isinstance(node, ast.Import):
                deps.update(a.name for a in node.names)
        graph[name] = {d for d in deps if d.startswith("cosim") and d != name}
    return graph


def test_framework_names_no_application():
    for path in COSIM.rglob("*.py"):
        text = path.read_text()
        assert "single_blow" not in text, path
        tree = ast.parse(text)
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and not node.level:
                assert not (node.module or "").startswith(("scenarios", "components")), (path, node.module)
            elif isinstance(node, ast.Import):
                assert not any(a.name.startswith(("scenarios", "components")) for a in node.names), path


def test_no_two_cosim_modules_import_each_other():
    graph = _cosim_imports()
    assert "cosim.master" in graph and "cosim.system" in graph["cosim.testing"]
    mutual = sorted((a, b) for a, deps in graph.items() for b in deps if a < b and a in graph.get(b, set()))
    assert mutual == []


# ---------------------------------------------------------------- pilecosim's own declarations
def _installed() -> bool:
    try:
        metadata.distribution("pilecosim")
    except metadata.PackageNotFoundError:
        return False
    return True


@pytest.mark.skipif(not _installed(), reason="pilecosim is not installed (its entry points are package metadata)")
def test_pilecosim_registers_its_scenarios(capsys):
    eps = {ep.name: ep for ep in metadata.distribution("pilecosim").entry_points if ep.group == "cosim.scenarios"}
    assert {"britannia", "single_blow", "two_mass"} <= set(eps)
    for name in eps:
        assert load_scenario(name).name == name
    assert scenario_mod.default_scenario().name == "britannia"
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "single_blow" in out and "[default]" in out and "two_mass" in out
