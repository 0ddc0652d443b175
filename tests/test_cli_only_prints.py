"""Only the command line prints or ends the process: library modules return values and raise.

An AST scan of every module of fctl outside ``fctl/cli/`` (and the two entry modules): no call
to ``print``, ``sys.exit`` or ``exit``/``quit``; no module-level ``raise SystemExit`` except
under ``if __name__ == "__main__":``, where a module hands over to ``fctl.cli``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import fctl

ROOT = Path(fctl.__file__).resolve().parent
# The command line itself, and the two ways into it (the console script and ``python -m fctl``).
ALLOWED = ("cli/", "entry.py", "__main__.py")


def _library_modules() -> list[Path]:
    return [
        p
        for p in sorted(ROOT.rglob("*.py"))
        if not p.relative_to(ROOT).as_posix().startswith(ALLOWED)
    ]


def _main_guards(tree: ast.Module) -> set[int]:
    """Line numbers of the statements under ``if __name__ == "__main__":``."""
    lines: set[int] = set()
    for node in tree.body:
        if (
            isinstance(node, ast.If)
            and isinstance(node.test, ast.Compare)
            and isinstance(node.test.left, ast.Name)
            and node.test.left.id == "__name__"
        ):
            for sub in node.body:
                for inner in ast.walk(sub):
                    if hasattr(inner, "lineno"):
                        lines.add(inner.lineno)
    return lines


def _offences(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    guarded = _main_guards(tree)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            if isinstance(f, ast.Name) and f.id in ("print", "exit", "quit"):
                found.append(f"line {node.lineno}: {f.id}()")
            elif (
                isinstance(f, ast.Attribute)
                and f.attr == "exit"
                and isinstance(f.value, ast.Name)
                and f.value.id in ("sys", "os")
            ):
                found.append(f"line {node.lineno}: {f.value.id}.exit()")
        elif isinstance(node, ast.Raise) and node.lineno not in guarded:
            exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            if isinstance(exc, ast.Name) and exc.id == "SystemExit":
                found.append(f"line {node.lineno}: raise SystemExit")
    return sorted(found, key=lambda text: int(text.split(":")[0].split()[1]))


@pytest.mark.parametrize("path", _library_modules(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_library_modules_neither_print_nor_exit(path: Path) -> None:
    assert _offences(path) == []


def test_the_scan_finds_what_it_forbids(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text(
        "import sys\nprint('x')\nsys.exit(2)\nraise SystemExit(1)\n"
        "if __name__ == '__main__':\n    raise SystemExit(0)\n",
        encoding="utf-8",
    )
    assert _offences(bad) == ["line 2: print()", "line 3: sys.exit()", "line 4: raise SystemExit"]
