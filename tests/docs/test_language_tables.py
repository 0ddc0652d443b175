"""docs/language.md lists the registered laws, events, sensors and drives exactly as the registries have them."""

from pathlib import Path

from fctl.registry.tables import drive_table, event_table, fill, law_table, sensor_table

DOC = Path(__file__).resolve().parents[2] / "docs" / "language.md"


def test_the_law_and_event_tables_are_the_registrys() -> None:
    text = DOC.read_text(encoding="utf-8")
    assert law_table() in text and event_table() in text
    assert fill(text) == text, "run: python -m fctl.registry.tables docs/language.md"
    for name in ("serial", "parallel", "parallel10", "avoid"):
        assert f"| `{name}` |" in law_table()
    # A | inside a cell is escaped, or the table would split there.
    assert "`waypoint ({value} \\| last) reached`" in event_table()


def test_the_sensor_table_is_the_registrys() -> None:
    text = DOC.read_text(encoding="utf-8")
    assert sensor_table() in text
    # Settings with their defaults in units, fields with their units.
    row = next(line for line in sensor_table().splitlines() if line.startswith("| `position` |"))
    assert "`noise` (0 m)" in row and "`heading` (off)" in row and "`noise_theta` (0deg)" in row
    assert "`x` (m)" in row and "`fresh` (flag)" in row


def test_the_drive_table_is_the_registry_s() -> None:
    text = DOC.read_text(encoding="utf-8")
    assert drive_table() in text
    assert fill(text) == text, "run: python -m fctl.registry.tables docs/language.md"
    rows = {line.split(" | ")[0]: line for line in drive_table().splitlines()[2:]}
    assert set(rows) == {"| `diffdrive`", "| `omni`", "| `ackermann`"}
    assert "`unicycle`, `velocity`" in rows["| `omni`"] and "`velocity`" not in rows["| `ackermann`"]
    assert "`offset` (0.1 m)" in rows["| `diffdrive`"] and "`wheelbase` (required, m)" in rows["| `ackermann`"]
