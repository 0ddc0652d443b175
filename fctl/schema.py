"""The schema of a tick's per-robot state: every quantity a tick holds for every robot, once.

Each field has a name, a dimension (its SI unit follows from it), a kind (a float, a 0/1 flag,
a mode index), a shape (one value per robot, one per robot and obstacle ray, or one per robot
and other robot), the phase of the tick that fills it and, where trajectory.csv logs it, its
column. The engine fills the fields of a tick into one ``fctl.engine.state.TickState`` of
(scenarios, robots) arrays; the laws' inputs (``LawInputs``), the guards' (``GuardInputs``), the
step API's ``Observation``, the observers' ``Frame``, trajectory.csv's columns, ``Results`` and
``RunData`` read their arrays from it under these names. A registered sensor's fields join the
schema from their registration (``sensor_field``), so a new sensor reaches all of them without
a line here.

The order of ``TICK_FIELDS`` is the order of trajectory.csv's logged columns (after ``t``,
``robot`` and ``target``, which are the tick's and the team's, not a robot's state).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal, Protocol

import numpy as np

Kind = Literal["float", "flag", "index"]
# (S, N): one value per robot; (S, N, R): per robot and obstacle ray; (S, N, N): per robot and
# other robot (entry [i, j]: what robot i measured of robot j).
Per = Literal["robot", "ray", "other"]
# When in a tick a field is filled: the poses the tick starts from, what the sensors measured,
# what the automaton and the laws decided, the commands applied after saturation, and ground
# truth (never sensed: for logs, rewards and metrics only).
Phase = Literal["pose", "sensed", "decided", "applied", "truth"]
PHASES: tuple[Phase, ...] = ("pose", "sensed", "decided", "applied", "truth")

# The SI unit of each dimension a field may have (the dimensions of fctl.dsl.units).
SI_UNITS: Mapping[str, str] = MappingProxyType({
    "length": "m", "angle": "rad", "time": "s", "rate": "Hz", "speed": "m/s",
    "angular_speed": "rad/s", "accel": "m/s^2", "angular_accel": "rad/s^2", "none": "",
})  # fmt: skip


class TickFields(Protocol):
    """A tick's state read by field name (``fctl.engine.state.TickState``): what a law's or an
    event's ``field(name)`` reads."""

    def __getitem__(self, name: str) -> np.ndarray: ...


@dataclass(frozen=True)
class TickField:
    """One named per-robot quantity of a tick. ``column``: its trajectory.csv column (None: not
    logged); ``optional``: only runs that have the quantity hold it (and write its column):
    ``vy`` and ``proposed_vy``, a holonomic drive's."""

    name: str
    dim: str
    doc: str
    phase: Phase
    kind: Kind = "float"
    per: Per = "robot"
    column: str | None = None
    optional: bool = False

    @property
    def unit(self) -> str:
        """The SI unit (empty for flags, indices and pure numbers)."""
        return "" if self.kind != "float" else SI_UNITS[self.dim]


def _f(name: str, dim: str, phase: Phase, doc: str, *, kind: Kind = "float", per: Per = "robot", logged: bool | str = False, optional: bool = False) -> TickField:
    column = name if logged is True else (logged or None)
    return TickField(name, dim, doc, phase, kind, per, column, optional)


# The built-in fields, logged ones in trajectory.csv's column order.
TICK_FIELDS: tuple[TickField, ...] = (
    _f("x", "length", "pose", "position, world frame", logged=True),
    _f("y", "length", "pose", "position, world frame", logged=True),
    _f("theta", "angle", "pose", "heading, world frame", logged=True),
    _f("v", "speed", "applied", "forward speed commanded this tick, after saturation", logged=True),
    _f("omega", "angular_speed", "applied", "turn rate commanded this tick, after saturation", logged=True),
    _f("vy", "speed", "applied", "lateral speed (to the left) of a holonomic drive; zero for the others", logged=True, optional=True),
    _f("mode", "none", "decided", "the active mode, an index into the automaton's mode names (logged by name)", kind="index", logged=True),
    _f("d", "length", "truth", "true distance to the robot's target", logged=True),
    _f("beta", "angle", "truth", "true bearing of the target in the robot's frame", logged=True),
    _f("gamma", "angle", "truth", "true heading of the target relative to the robot's", logged=True),
    _f("d_meas", "length", "sensed", "measured distance to the target (held while lost; logged 0 for the leader)", logged=True),
    _f("beta_meas", "angle", "sensed", "measured bearing of the target (held while lost; logged 0 for the leader)", logged=True),
    _f("lost", "none", "sensed", "the target was not measured this sample", kind="flag", logged=True),
    _f("d0", "length", "decided", "the active mode's distance set-point (logged 0 for the leader)", logged=True),
    _f("beta0", "angle", "decided", "the active mode's bearing set-point (logged 0 for the leader)", logged=True),
    _f("obstacle_nearest", "length", "sensed", "nearest obstacle hit from the fan's mount, inf for none (logged as the fan's range)", logged="obstacle"),
    _f("gamma_meas", "angle", "sensed", "measured relative heading of the target (held while lost)"),
    _f("ever_seen", "none", "sensed", "the target has been measured at least once", kind="flag"),
    _f("v_target", "speed", "sensed", "the target's forward speed, as it broadcast it (after the link's delay)"),
    _f("omega_target", "angular_speed", "sensed", "the target's turn rate, as it broadcast it"),
    _f("obstacle_alpha", "angle", "sensed", "the angle to the nearest obstacle contour, [0, 2 pi)"),
    _f("obstacle_seen", "none", "sensed", "a contour is in the fan's sight", kind="flag"),
    _f("obstacle_ranges", "length", "sensed", "each fan ray's range from the mount, the fan's range where it hit nothing", per="ray"),
    _f("obstacle_hit", "none", "sensed", "each fan ray hit something", kind="flag", per="ray"),
    _f("obstacle_engaged", "none", "decided", "a contour in sight engages avoidance (the avoid term's band, a hysteresis)", kind="flag"),
    _f("position_error", "length", "decided", "distance of the measured target position from the set-point, body frame (0 for the leader)"),
    _f("proposed_v", "speed", "decided", "forward speed the automaton's laws ask for, before saturation"),
    _f("proposed_omega", "angular_speed", "decided", "turn rate the laws ask for, before saturation"),
    _f("proposed_vy", "speed", "decided", "lateral speed the laws ask of a holonomic drive, before saturation", optional=True),
)

FIELDS: Mapping[str, TickField] = MappingProxyType({f.name: f for f in TICK_FIELDS})
# trajectory.csv's columns before the per-robot state: the tick and the team, not a robot's state.
KEY_COLUMNS = ("t", "robot", "target")


def logged(fields: Iterable[TickField] = TICK_FIELDS, *, optional: bool = False) -> tuple[TickField, ...]:
    """The fields trajectory.csv has a column of, in column order; optional ones if asked."""
    return tuple(f for f in fields if f.column is not None and (optional or not f.optional))


def columns(*, optional: bool = False) -> tuple[str, ...]:
    """trajectory.csv's header from the built-in fields (the registered sensors' follow)."""
    return (*KEY_COLUMNS, *(f.column for f in logged(optional=optional) if f.column is not None))


def sensor_field(qualified: str, dim: str, *, flag: bool, per: Literal["robot", "other"], csv: bool, doc: str) -> TickField:
    """The schema entry of a registered sensor's field (``gps.x``), from its registration
    (``fctl.registry.sensors.Field``): logged under its qualified name when it is per robot
    and its sensor logs it."""
    return TickField(
        qualified, dim, doc, "sensed", "flag" if flag else "float", per, qualified if csv and per == "robot" else None
    )


def table(fields: Iterable[TickField] = TICK_FIELDS) -> str:
    """The schema as a Markdown table (docs/architecture.md, "The tick's state")."""
    rows = ["| field | unit | shape | phase | trajectory.csv | meaning |", "|---|---|---|---|---|---|"]
    shapes = {"robot": "(S, N)", "ray": "(S, N, R)", "other": "(S, N, N)"}
    for f in fields:
        unit = f.unit or ("0/1" if f.kind == "flag" else "index" if f.kind == "index" else "")
        rows.append(f"| `{f.name}` | {unit} | {shapes[f.per]} | {f.phase} | {f'`{f.column}`' if f.column else ''} | {f.doc} |")
    return "\n".join(rows) + "\n"
