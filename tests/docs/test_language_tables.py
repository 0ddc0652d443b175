"""docs/language.md lists the registered laws and events exactly as the registry has them."""

from pathlib import Path

from fctl.registry.tables import event_table, fill, law_table

DOC = Path(__file__).resolve().parents[2] / "docs" / "language.md"


def test_the_law_and_event_tables_are_the_registrys() -> None:
    text = DOC.read_text(encoding="utf-8")
    assert law_table() in text and event_table() in text
    assert fill(text) == text, "run: python -m fctl.registry.tables docs/language.md"
    for name in ("serial", "parallel", "parallel10", "avoid"):
        assert f"| `{name}` |" in law_table()
    # A | inside a cell is escaped, or the table would split there.
    assert "`waypoint ({value} \\| last) reached`" in event_table()
