"""Every test docs/reliability.md names as the proof of a promise exists.

The page maps promises to tests (`path::test`, later `::test` of the same file, or a file named
by its base name). A renamed or deleted test would leave a promise with no proof and the page
would not say so; this keeps the mapping honest.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "reliability.md"
# `tests/x/test_y.py`, `test_y.py` or `::name` (with an optional `[param]`), in the order they appear.
REFERENCE = re.compile(r"(?P<file>(?:tests/[\w/]+/)?test_\w+\.py)|::(?P<name>test_\w+)")


def _test_files() -> dict[str, list[Path]]:
    by_name: dict[str, list[Path]] = {}
    for path in (ROOT / "tests").rglob("test_*.py"):
        by_name.setdefault(path.name, []).append(path)
    return by_name


def _resolve(reference: str, by_name: dict[str, list[Path]]) -> Path | None:
    if "/" in reference:
        path = ROOT / reference
        return path if path.is_file() else None
    found = by_name.get(reference, [])
    return found[0] if len(found) == 1 else None


def test_every_test_the_page_names_exists() -> None:
    by_name = _test_files()
    current: Path | None = None
    missing: list[str] = []
    named = 0
    for match in REFERENCE.finditer(PAGE.read_text()):
        if match.group("file"):
            current = _resolve(match.group("file"), by_name)
            if current is None:
                missing.append(f"file {match.group('file')} (absent, or its base name is ambiguous)")
            continue
        name = match.group("name")
        named += 1
        if current is None:
            missing.append(f"::{name} (no file before it)")
        elif not re.search(rf"^(?:async )?def {name}\(", current.read_text(), re.M):
            missing.append(f"{current.relative_to(ROOT)}::{name}")
    assert named > 50, named  # the page names tests; a broken pattern would pass vacuously
    assert not missing, "docs/reliability.md names tests that do not exist:\n" + "\n".join(missing)
