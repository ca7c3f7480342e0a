"""The files an exported FMU carries are declared (cosim.fmi.export.BUNDLED_*), not scanned.

This test keeps the declaration honest: every cosim module that the bundled packages or
the bundled cosim files import (at any depth, also inside functions) must be in the list,
so an FMU never fails with ModuleNotFoundError in a host that cannot import the project.
"""

from __future__ import annotations

import ast
from pathlib import Path

from cosim.fmi.export import BUNDLED_COSIM, BUNDLED_PACKAGES

REPO = Path(__file__).resolve().parent.parent


def _module_file(module: str) -> str | None:
    rel = module.replace(".", "/")
    for cand in (f"{rel}.py", f"{rel}/__init__.py"):
        if (REPO / cand).is_file():
            return cand
    return None


def _imported_cosim_files(path: Path) -> set[str]:
    rel = path.relative_to(REPO)
    package = list(rel.parent.parts)
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        modules: list[str] = []
        if isinstance(node, ast.Import):
            modules = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            mod = ".".join([*base, *(node.module.split(".") if node.module else [])])
            modules = [mod] + [f"{mod}.{a.name}" for a in node.names]  # `from cosim import fmu`
        for mod in modules:
            if mod.split(".")[0] != "cosim":
                continue
            parts = mod.split(".")
            for k in range(1, len(parts) + 1):  # a package import runs its __init__ too
                f = _module_file(".".join(parts[:k]))
                if f is not None:
                    found.add(f)
    return found


def test_every_cosim_module_the_bundle_imports_is_declared() -> None:
    sources = [p for pkg in BUNDLED_PACKAGES for p in (REPO / pkg).rglob("*.py")]
    sources += [REPO / rel for rel in BUNDLED_COSIM]
    assert sources
    missing = {}
    for src in sources:
        for f in _imported_cosim_files(src) - set(BUNDLED_COSIM):
            missing.setdefault(f, []).append(str(src.relative_to(REPO)))
    assert not missing, f"cosim files imported by bundled code but not in BUNDLED_COSIM: {missing}"


def test_declared_files_exist_and_the_slave_needs_no_fmpy() -> None:
    for rel in BUNDLED_COSIM:
        assert (REPO / rel).is_file(), rel
        tree = ast.parse((REPO / rel).read_text(encoding="utf-8"))
        top = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        top |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module and not n.level}
        assert not top & {"fmpy", "networkx", "scipy"}, (rel, top)
