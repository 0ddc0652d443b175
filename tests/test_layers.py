"""Layers read one way: the language, the scenario types and the sensing never import the
simulator or the engine (docs/architecture.md); the kernel imports no PyBullet."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "fctl"

# package -> module prefixes it must not import (at module level or inside functions)
FORBIDDEN = {
    "dsl": ("fctl.sim", "fctl.engine", "pybullet"),
    "scenario": ("fctl.sim", "fctl.engine", "fctl.dsl", "pybullet"),
    "sensing": ("fctl.sim", "fctl.engine", "fctl.dsl", "pybullet"),
    "automaton": ("fctl.sim", "fctl.engine", "fctl.dsl", "pybullet"),
    "controllers": ("fctl.sim", "fctl.engine", "fctl.dsl", "pybullet"),
    "registry": ("fctl.sim", "fctl.engine", "pybullet"),
}
PURE_ENGINE = ("kernel.py", "laws.py", "neighbours.py", "leader.py", "safety.py", "observation.py")


def _imports(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def _violations(path: Path, forbidden: tuple[str, ...]) -> list[str]:
    return sorted(n for n in _imports(path) if any(n == f or n.startswith(f + ".") for f in forbidden))


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_lower_layers_never_import_the_simulator(package: str) -> None:
    bad = {
        str(p.relative_to(PACKAGE)): v
        for p in sorted((PACKAGE / package).rglob("*.py"))
        if (v := _violations(p, FORBIDDEN[package]))
    }
    assert not bad, bad


def test_the_tick_kernel_touches_no_pybullet() -> None:
    bad = {
        name: v
        for name in PURE_ENGINE
        if (v := _violations(PACKAGE / "engine" / name, ("pybullet", "fctl.sim")))
    }
    assert not bad, bad


def test_pybullet_is_imported_only_through_the_quiet_import() -> None:
    # A plain `import pybullet` prints PyBullet's build-time banner on the terminal.
    direct = sorted(
        str(p.relative_to(PACKAGE))
        for p in PACKAGE.rglob("*.py")
        if p.name != "quiet.py" and "pybullet" in _imports(p)
    )
    assert not direct, direct
