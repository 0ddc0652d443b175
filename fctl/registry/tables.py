"""The tables of docs/language.md that list the registered laws, events, sensors and drives,
made from the registries.

The built-ins are documented where they are registered; this writes the tables between the
markers ``<!-- BEGIN laws -->`` / ``<!-- END laws -->`` (and ``events``, ``sensors``,
``drives``) of a Markdown file, so the docs cannot drift from the code
(tests/docs/test_language_tables.py)::

    python -m fctl.registry.tables docs/language.md       # rewrite the tables in place
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from fctl.registry.drives import Setting, all_drives
from fctl.registry.events import all_events
from fctl.registry.laws import Param, all_laws
from fctl.registry.sensors import Field, SensorSetting, all_sensors

_UNIT = {
    "length": " m", "time": " s", "speed": " m/s", "angular_speed": " rad/s", "rate": " Hz",
    "torque": " N m", "angle": " rad",
}  # fmt: skip


def _default(p: Param | Setting) -> str:
    if p.default is None:
        return f"required, {_UNIT.get(p.dim, p.dim).strip()}"
    return _number(p.default, p.dim)


def _number(value: float, dim: str) -> str:
    if dim == "angle":
        return f"{math.degrees(value):g}deg"
    return f"{value:g}{_UNIT.get(dim, '')}"


def law_table(builtin_only: bool = True) -> str:
    """Markdown: one row per law, its slot of eq. (12), parameters with defaults, its doc."""
    rows = ["| law | slot | parameters (default) | what it does |", "|---|---|---|---|"]
    for name, law in all_laws().items():
        if builtin_only and not law.builtin:
            continue
        params = ", ".join(f"`{k}` ({_default(p)})" for k, p in law.params.items()) or "-"
        slot = law.slot + ("" if law.blendable else ", alone")
        rows.append(f"| `{name}` | {slot} | {params} | {law.doc} |")
    return "\n".join(rows) + "\n"


def event_table(builtin_only: bool = True) -> str:
    """Markdown: one row per event, every syntax it is written in, what it means."""
    rows = ["| event | written | true when |", "|---|---|---|"]
    for name, ev in all_events().items():
        if builtin_only and not ev.builtin:
            continue
        # The canonical form first, then the other ways to write it (a {cmp} form says less).
        forms = [ev.written.text] + [t.text for t in ev.syntax if t.text != ev.written.text and "{cmp}" not in t.text]
        written = ", ".join("`" + f.replace("|", "\\|") + "`" for f in forms)
        rows.append(f"| `{name}` | {written} | {ev.doc} |")
    return "\n".join(rows) + "\n"


def _setting(s: SensorSetting) -> str:
    if s.kind == "bool":
        return "on" if s.default else "off"
    if s.kind == "choice":
        return f"{s.default}; or " + ", ".join(c for c in s.choices if c != s.default)
    if isinstance(s.default, tuple):
        return "..".join(_number(t, s.dim) for t in s.default)
    if s.default is None:
        return "none"
    return _number(float(s.default), s.dim)


def _field(name: str, f: Field) -> str:
    unit = "flag" if f.flag else {**_UNIT, "angle": " rad"}.get(f.dim, "").strip()
    shape = "per other robot" if f.per == "other" else ""
    about = ", ".join(x for x in (unit, shape, "" if f.logged else "not in trajectory.csv") if x)
    return f"`{name}` ({about})" if about else f"`{name}`"


def sensor_table(builtin_only: bool = True) -> str:
    """Markdown: one row per sensor kind a ``sensor`` statement may fit, its own settings with
    defaults, its reading's fields (unit, shape), what it measures. Every sensor also has
    ``rate`` and ``fitted``; the neighbour sensor, which has no instances, has no row."""
    rows = ["| sensor | settings (default) | fields | what it measures |", "|---|---|---|---|"]
    for name, sensor in all_sensors().items():
        if (builtin_only and not sensor.builtin) or not sensor.fittable:
            continue
        # The engine's own sensor's settings are its statement's, tabled there.
        own = f"those of the `{name}` statement" if sensor.section else ", ".join(f"`{k}` ({_setting(s)})" for k, s in sensor.settings.items())
        settings = own or "-"
        fields = ", ".join(_field(k, f) for k, f in sensor.fields.items())
        rows.append(f"| `{name}` | {settings} | {fields} | {sensor.doc} |")
    return "\n".join(rows) + "\n"




def drive_table(builtin_only: bool = True) -> str:
    """Markdown: one row per drive, the law commands it accepts, its own profile settings with
    their defaults (or units, when required), what it is."""
    rows = ["| drive | commands | settings (default) | what it is |", "|---|---|---|---|"]
    for name, drive in all_drives().items():
        if builtin_only and not drive.builtin:
            continue
        commands = ", ".join(f"`{c}`" for c in sorted(drive.accepts, key=("unicycle", "velocity").index))
        settings = "; ".join(f"`{k}` ({_default(s)}): {s.doc}" for k, s in drive.settings.items()) or "-"
        rows.append(f"| `{name}` | {commands} | {settings} | {drive.doc} |")
    return "\n".join(rows) + "\n"


TABLES = {"laws": law_table, "events": event_table, "sensors": sensor_table, "drives": drive_table}


def fill(text: str) -> str:
    """``text`` with every marked table replaced by the registry's."""
    for key, make in TABLES.items():
        begin, end = f"<!-- BEGIN {key} -->\n", f"<!-- END {key} -->"
        first = text.find(begin)
        last = text.find(end, first)
        if first >= 0 and last >= 0:
            text = text[: first + len(begin)] + make() + text[last:]
    return text


def main(argv: list[str]) -> int:
    for name in argv:
        path = Path(name)
        path.write_text(fill(path.read_text(encoding="utf-8")), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
