"""Layers read one way (docs/architecture.md): the language, the scenario types and the sensing
never import the simulator or the engine; the engine knows the simulator only through its
``Backend`` protocol; what reads a run directory never reaches back into the run; no module
imports another's private names; and no two modules import each other at module level."""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "fctl"

# The layers that read a run directory (or draw one) and so never reach back into the run.
_RUN_ITSELF = ("fctl.sim", "fctl.engine", "fctl.run", "fctl.batch", "fctl.cli", "pybullet")

# package or top-level module -> module prefixes it must not import (at module level or inside
# functions)
FORBIDDEN = {
    # The language compiles to a Scenario; it never runs, judges or draws one (``fctl check``
    # reads only the run directory's size rules, fctl.results.record).
    "dsl": ("fctl.sim", "fctl.engine", "fctl.expect", "fctl.run", "fctl.batch", "fctl.plot", "fctl.render", "pybullet"),
    "scenario": ("fctl.sim", "fctl.engine", "fctl.dsl", "pybullet"),
    "sensing": ("fctl.sim", "fctl.engine", "fctl.dsl", "pybullet"),
    # A registered sensor is array arithmetic on poses and ray hits, like the sensing models.
    "sensors": ("fctl.sim", "fctl.engine", "fctl.dsl", "pybullet"),
    "automaton": ("fctl.sim", "fctl.engine", "fctl.dsl", "pybullet"),
    "controllers": ("fctl.sim", "fctl.engine", "fctl.dsl", "pybullet"),
    "registry": ("fctl.sim", "fctl.engine", "pybullet"),
    # The engine asks a Backend; fctl.sim implements one and imports the engine.
    "engine": ("fctl.sim", "pybullet", "matplotlib", "fctl.plot", "fctl.render", "fctl.expect"),
    # The one reader and writer of a run directory: no run, no figures, no language.
    "results": (*_RUN_ITSELF, "fctl.dsl", "fctl.plot", "fctl.render", "fctl.expect", "matplotlib"),
    # Figures read results; they neither run nor render nor parse.
    "plot": (*_RUN_ITSELF, "fctl.dsl", "fctl.render", "fctl.expect"),
    # Renders rebuild the world in PyBullet (fctl.sim.build) from a run's files; no matplotlib.
    "render": ("fctl.engine", "fctl.run", "fctl.batch", "fctl.cli", "fctl.dsl", "fctl.expect", "matplotlib"),
    # The native world is planar geometry; its backend steps the drives with the very function
    # PyBullet's kinematic mode calls (fctl.sim.dynamics) and touches nothing else of fctl.sim.
    "world2d": ("pybullet", "fctl.sim", "fctl.dsl", "fctl.plot", "fctl.render", "matplotlib"),
    # The evaluator reads results and the types the compiler builds, nothing else of the language.
    "expect": (*_RUN_ITSELF, "fctl.dsl", "fctl.plot", "fctl.render", "matplotlib"),
}
# Exceptions to a prefix above: modules a layer may import although their prefix is forbidden.
ALLOWED = {"expect": ("fctl.dsl.expectations",), "world2d": ("fctl.sim.dynamics",)}
PURE_ENGINE = ("kernel.py", "laws.py", "neighbours.py", "leader.py", "safety.py", "observation.py", "sensor_slots.py")


def _sources(layer: str) -> list[Path]:
    module = PACKAGE / f"{layer}.py"
    return [module] if module.is_file() else sorted((PACKAGE / layer).rglob("*.py"))


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _absolute(node: ast.ImportFrom, path: Path) -> str:
    """The module a ``from ... import`` names, relative imports made absolute."""
    if not node.level:
        return node.module or ""
    package = _module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    base = package[: len(package) - node.level + 1]
    return ".".join([*base, node.module] if node.module else base)


def _imports(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            module = _absolute(node, path)
            names.add(module)
            names.update(f"{module}.{alias.name}" for alias in node.names)
    return names


def _violations(path: Path, forbidden: tuple[str, ...], allowed: tuple[str, ...] = ()) -> list[str]:
    def under(name: str, prefixes: tuple[str, ...]) -> bool:
        return any(name == f or name.startswith(f + ".") for f in prefixes)

    return sorted(n for n in _imports(path) if under(n, forbidden) and not under(n, allowed))


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_each_layer_imports_only_what_lies_below_it(layer: str) -> None:
    bad = {
        str(p.relative_to(PACKAGE)): v
        for p in _sources(layer)
        if (v := _violations(p, FORBIDDEN[layer], ALLOWED.get(layer, ())))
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


def test_every_fctl_import_names_a_module_of_this_checkout() -> None:
    # A moved module's old name may still import from another installed copy of fctl (an
    # editable install elsewhere extends the package's path), so a stale import would pass
    # silently with the old code: every `fctl.x` imported by fctl, the tests or bench must be
    # a module here.
    root = PACKAGE.parent
    bad: list[str] = []
    for folder in ("fctl", "tests", "bench"):
        for path in sorted((root / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Import):
                    named = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and (node.level == 0 or folder == "fctl"):
                    named = [_absolute(node, path) if folder == "fctl" else node.module or ""]
                else:
                    continue
                bad.extend(
                    f"{path.relative_to(root)}:{node.lineno}: {n}"
                    for n in named
                    if (n == "fctl" or n.startswith("fctl.")) and n not in MODULES
                )
    assert not bad, "\n".join(bad)


def test_no_module_imports_another_modules_private_names() -> None:
    # `from fctl.a import _b` (or `a._b` through `from fctl import a`) reaches past a's
    # interface: a name another module needs is public, or the code moves to where it is used.
    bad: list[str] = []
    for name, path in sorted(MODULES.items()):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        aliases: dict[str, str] = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                source = _absolute(node, path)
                if not source.startswith("fctl"):
                    continue
                for alias in node.names:
                    if f"{source}.{alias.name}" in MODULES:
                        aliases[alias.asname or alias.name] = f"{source}.{alias.name}"
                    elif _private(alias.name) and source != name:
                        bad.append(f"{name}: from {source} import {alias.name}")
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.asname and alias.name in MODULES:
                        aliases[alias.asname] = alias.name
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in aliases
                and _private(node.attr)
                and aliases[node.value.id] != name
            ):
                bad.append(f"{name}: {aliases[node.value.id]}.{node.attr}")
    assert not bad, "\n".join(bad)


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


# ---- no import cycle at module level ------------------------------------------------------


def _type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _module_level(body: list[ast.stmt]) -> Iterator[ast.Import | ast.ImportFrom]:
    """The imports a module runs when it is imported: not inside functions or classes, not
    under ``if TYPE_CHECKING:``."""
    for node in body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        elif isinstance(node, ast.If):
            if not _type_checking(node.test):
                yield from _module_level(node.body)
            yield from _module_level(node.orelse)
        elif isinstance(node, ast.Try):
            for block in (node.body, *(h.body for h in node.handlers), node.orelse, node.finalbody):
                yield from _module_level(block)
        elif isinstance(node, ast.With):
            yield from _module_level(node.body)


def _module_graph() -> dict[str, set[str]]:
    """Each fctl module -> the fctl modules its module-level imports load. ``from p import m``
    with m a module depends on m (a package's own ``__init__`` runs first for any submodule,
    which is not an edge of its own); ``from m import name`` on m."""
    graph: dict[str, set[str]] = {}
    for name, path in MODULES.items():
        deps: set[str] = set()
        for node in _module_level(ast.parse(path.read_text(encoding="utf-8")).body):
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name in MODULES)
                continue
            source = _absolute(node, path)
            for alias in node.names:
                if f"{source}.{alias.name}" in MODULES:
                    deps.add(f"{source}.{alias.name}")
                elif source in MODULES:
                    deps.add(source)
        deps.discard(name)
        graph[name] = deps
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_no_import_cycle_at_module_level() -> None:
    graph = _module_graph()
    assert len(graph) > 100 and sum(map(len, graph.values())) > 200  # the walk found imports
    cycles = _cycles(graph)
    assert not cycles, "\n".join(
        " <-> ".join(c) + ": " + "; ".join(f"{a} -> {b}" for a in c for b in sorted(graph[a]) if b in c)
        for c in cycles
    )


def test_the_cycle_finder_finds_a_cycle() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert _cycles(graph) == [["a", "b", "c"]]


@pytest.mark.parametrize("layer", ["results", "render", "expect"])
def test_what_a_layer_loads_at_module_level_imports_no_matplotlib(layer: str) -> None:
    # Through every module it reaches: the rule above sees only the layer's own files.
    graph = _module_graph()
    seen: set[str] = set()
    todo = [_module_name(p) for p in _sources(layer)]
    while todo:
        name = todo.pop()
        if name not in seen:
            seen.add(name)
            todo.extend(graph[name])
    bad = sorted(
        n
        for n in seen
        for node in _module_level(ast.parse(MODULES[n].read_text(encoding="utf-8")).body)
        if any(
            m == "matplotlib" or m.startswith("matplotlib.")
            for m in (
                [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            )
        )
    )
    assert not bad, bad
