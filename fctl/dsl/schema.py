"""The vocabulary of the language: every parameter a mission may set, its dimension and range.

The grammar says *how* a parameter is written (``name=value``); this module says *which* names
exist where and what values they take, so that checking, ``--set`` overrides, the compiler and
docs/language.md share one table. Law parameters come from the law registry
(``law_specs``), a registered sensor's settings from the sensor registry (``sensor_specs``),
event numbers from the event registry; blend weights' defaults from
``fctl.automaton.model.BLEND_PARAMS``; the ``neighbour`` and ``obstacle`` sections from those two
sensors' registrations (``fctl.sensors.neighbour``, ``fctl.sensors.obstacle``), whose defaults
are the dataclasses' of ``fctl.scenario.spec``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from fctl.choices import DYNAMICS, SIMULATORS, TRAJECTORY_FORMATS
from fctl.scenario.spec import MAX_RATE, MAX_RAYS, MAX_TEAM, MIN_RATE
from fctl.seeds import MAX_SEED, SEED_RULE

if TYPE_CHECKING:
    from fctl.registry.sensors import SensorSetting


@dataclass(frozen=True)
class Spec:
    """What one parameter accepts.

    kind: number (with ``dim``), integer, bool, choice (of ``choices``), interval (of ``dim``),
    point (of lengths, with an optional heading). rule: the range its SI value must lie in
    (see ``RULES``). field: where the value goes in the spec dataclass (``faults.dropout``).
    ramp: whether it may be a ramp ``a -> b over T`` (mode parameters only).
    """

    kind: str = "number"
    dim: str = "none"
    rule: str = "any"
    choices: tuple[str, ...] = ()
    field: str = ""
    ramp: bool = False
    doc: str = ""
    time_fn: bool = False  # may be a function of the time t (the leader's v and omega)


# rule -> (test on the SI value, what the message says it must be)
RULES: Mapping[str, tuple[Callable[[float], bool], str]] = {
    "any": (lambda x: True, "a number"),
    "positive": (lambda x: x > 0.0, "positive"),
    "nonnegative": (lambda x: x >= 0.0, "zero or positive"),
    "fraction": (lambda x: 0.0 <= x <= 1.0, "between 0 and 1"),
    "fov": (lambda x: 0.0 < x <= 2.0 * math.pi + 1e-12, "an angle in (0, 360deg]"),
    "serial_beta0": (
        lambda x: abs(x) < math.pi / 2.0,
        "within (-90deg, 90deg): eq. (3) divides by cos(beta0), singular at +-90deg",
    ),
    "side": (
        lambda x: abs(abs(x) - math.pi / 2.0) < 1e-9,
        "+90deg or -90deg: eq. (7)-(8) keep the target abeam; use serial for sloping formations",
    ),
    "count": (lambda x: x >= 1.0 and x <= 10_000, "a whole number from 1 to 10000"),
    "team": (lambda x: x >= 1.0 and x <= MAX_TEAM, f"a whole number from 1 to {MAX_TEAM}"),
    "rays": (lambda x: x >= 1.0 and x <= MAX_RAYS, f"a whole number from 1 to {MAX_RAYS}"),
    "seed": (lambda x: 0.0 <= x <= MAX_SEED, SEED_RULE),
    "robot": (lambda x: x >= 1.0, "a robot number, counting from 1"),
    "index": (lambda x: x >= 1.0, "a waypoint number, counting from 1"),
    "duration": (lambda x: 0.0 < x <= 1e6, "a positive time of at most 1e6 s"),
    "rate": (lambda x: MIN_RATE <= x <= MAX_RATE, f"a rate from {MIN_RATE:g} to {MAX_RATE:g} Hz"),
}


def _num(dim: str, rule: str = "any", doc: str = "", field: str = "", ramp: bool = False) -> Spec:
    return Spec("number", dim, rule, field=field, ramp=ramp, doc=doc)


def law_specs(name: str) -> Mapping[str, Spec]:
    """The parameters of the registered law ``name`` as Specs; empty for an unknown name.

    The law registry (``fctl.registry``) owns every law's parameters, units, ranges and
    defaults; this only puts them in the table shape the checks and overrides share.
    """
    from fctl.registry.laws import all_laws

    law = all_laws().get(name)
    if law is None:
        return {}
    return {
        pname: Spec("number", p.dim, p.rule, ramp=p.ramp, doc=p.doc) for pname, p in law.params.items()
    }


def sensor_specs(kind: str) -> Mapping[str, Spec]:
    """The settings of the registered sensor ``kind`` (its own and ``rate``, ``fitted``) as
    Specs; empty for an unknown kind. The sensor registry owns them, as the law registry owns
    a law's parameters; its range rules are a subset of ``RULES``."""
    from fctl.registry.sensors import all_sensors

    sensor = all_sensors().get(kind)
    if sensor is None:
        return {}
    return {name: _sensor_spec(s) for name, s in sensor.all_settings().items()}


def section_specs(kind: str) -> dict[str, Spec]:
    """The settings of the section of one of the engine's own sensors (``neighbour``,
    ``obstacle``), in its registration's order, as Specs: what ``SECTION_SPECS`` holds."""
    from fctl.registry.sensors import get_sensor

    return {name: _sensor_spec(s) for name, s in get_sensor(kind).settings.items()}


def _sensor_spec(s: SensorSetting) -> Spec:
    if s.kind == "bool":
        return Spec("bool", field=s.field, doc=s.doc)
    if s.kind == "choice":
        return Spec("choice", choices=s.choices, field=s.field, doc=s.doc)
    if s.kind == "integer":
        return Spec("integer", rule=s.rule, field=s.field, doc=s.doc)
    return Spec(s.kind, s.dim, s.rule, field=s.field, doc=s.doc)


BLEND_SPECS: Mapping[str, Spec] = {
    "alpha_s": _num(
        "none", "fraction", "weight of avoidance against serial tracking, eq. (12)", ramp=True
    ),
    "beta_a": _num(
        "none", "fraction", "weight of (avoid, serial) against parallel, eq. (12)", ramp=True
    ),
}

SECTION_SPECS: Mapping[str, Mapping[str, Spec]] = {
    # The engine's own two sensors: their sections' settings are their registrations'.
    "neighbour": section_specs("neighbour"),
    "obstacle": section_specs("obstacle"),
    "limits": {
        "v_max": _num("speed", "positive", "top speed"),
        "omega_max": _num("angular_speed", "positive", "top turn rate"),
        "wheel_speed_max": _num("angular_speed", "positive", "top wheel speed"),
        "accel_max": _num("accel", "positive", "top linear acceleration"),
        "alpha_max": _num("angular_accel", "positive", "top angular acceleration"),
    },
    "rates": {
        "control": _num("rate", "rate", "control ticks per second", "control_rate"),
        "physics": _num("rate", "rate", "physics steps per second", "physics_rate"),
        "log": _num("rate", "rate", "logged ticks per second", "log_rate"),
        "check": _num("rate", "rate", "collision and clearance checks per second", "check_rate"),
        "solver_iterations": Spec(
            "integer", rule="count", doc="physics solver iterations per step"
        ),
    },
    "switching": {
        "dwell": _num("time", "nonnegative", "minimum time in every mode", "default_dwell"),
        "zeno_window": _num("time", "positive", "window of the Zeno watchdog"),
        "zeno_switches": Spec(
            "integer",
            rule="count",
            field="zeno_max_switches",
            doc="switches in the window that count as Zeno",
        ),
    },
}

LEADER_SPECS: Mapping[str, Spec] = {
    "v": replace(_num("speed", "any", "the leader's speed"), time_fn=True),
    "omega": replace(_num("angular_speed", "any", "the leader's turn rate"), time_fn=True),
}

WAYPOINT_SPECS: Mapping[str, Spec] = {
    "speed": _num("speed", "positive", "cruising speed"),
    "tolerance": _num("length", "positive", "distance at which a waypoint counts as reached"),
    "heading_gain": _num("none", "positive", "gain of the heading controller"),
    "loop": Spec("bool", doc="start again after the last waypoint"),
}

LAYOUT_SPECS: Mapping[str, Spec] = {
    "spacing": _num("length", "positive", "distance between neighbouring robots"),
    "heading": _num("angle", "any", "heading of every robot"),
    "origin": Spec("point", "length", doc="position of robot 1"),
    "columns": Spec("integer", rule="team", doc="robots per row of a grid"),
    "size": Spec("integer", rule="team", doc="robots per platoon"),
    "head_beta0": _num("angle", "any", "bearing at which a platoon's head keeps the head before it"),
    "d": _num("length", "positive", "distance of each follower from its target (relative)"),
    "beta": _num("angle", "any", "bearing of its target from each follower (relative)"),
    "gamma": _num("angle", "any", "heading of each follower minus its target's (relative)"),
}

FOLLOWS_SPECS: Mapping[str, Spec] = {
    "shared": Spec("bool", doc="followers of one target may share a set-point (meet on one spot)"),
}

# ``links 1-2 d=1.2``: what one link of the interaction graph asks (fctl.scenario.links); a
# named graph's parameters (``links ring d=1``) apply to each of its links.
LINK_SPECS: Mapping[str, Spec] = {
    "dx": _num("length", "any", "desired displacement of the second robot from the first, x (world frame)"),
    "dy": _num("length", "any", "desired displacement of the second robot from the first, y (world frame)"),
    "d": _num("length", "positive", "desired distance between the two robots"),
    "bearing": _num("angle", "any", "desired bearing of the second robot seen from the first (world frame)"),
}

# The named graphs of ``links NAME``: each resolves to explicit links (fctl.dsl.links).
GRAPHS = ("ring", "complete", "within")

# The parameters that only a ``relative`` layout takes, and those it does not.
RELATIVE_ONLY = ("d", "beta", "gamma")

# ``start N [from M]``: robot N's (d, beta, gamma) relative to robot M, as the neighbour sensor
# would measure them (fctl.geometry.relative_state).
START_SPECS: Mapping[str, Spec] = {
    "d": _num("length", "positive", "distance between the two robots' centres"),
    "beta": _num("angle", "any", "bearing of the other robot from this robot's heading"),
    "gamma": _num("angle", "any", "this robot's heading minus the other robot's"),
}

SETTING_SPECS: Mapping[str, Spec] = {
    "duration": _num("time", "duration", "mission length"),
    "seed": Spec("integer", rule="seed", doc="seed of every random number of the run"),
    "dynamics": Spec(
        "choice", choices=DYNAMICS, doc="PyBullet multibody or kinematic poses"
    ),
    "integration": Spec(
        "choice", choices=("physics", "kinematic"), doc="the same as dynamics: PyBullet multibody or each drive's exact kinematic step"
    ),
    "collisions": Spec(
        "choice", choices=("log", "stop"), doc="a robot in contact carries on (logged) or stops"
    ),
    "simulator": Spec(
        "choice", choices=SIMULATORS, doc="what simulates the world: PyBullet, or the native 2-D world (kinematic runs only)"
    ),
    "trajectory": Spec(
        "choice", choices=TRAJECTORY_FORMATS, doc="the file the rows are logged to: trajectory.csv or a streamed trajectory.parquet"
    ),
    "hop_delay": _num("time", "nonnegative", "delay per hop of team events"),
}

# Settings written under two names: the other name -> the one the scenario has.
SETTING_ALIASES: Mapping[str, str] = {"integration": "dynamics"}

BOOL_WORDS: Mapping[str, bool] = {
    "on": True,
    "off": False,
    "true": True,
    "false": False,
    "yes": True,
    "no": False,
}

# Defaults of the language itself (the rest come from the model and fctl.scenario.spec).
DEFAULT_WORLD = "empty"
DEFAULT_ROBOT = "diffdrive"
DEFAULT_TEAM_SIZE = 4
DEFAULT_SPACING = 0.8  # the paper's d0
DEFAULT_LEADER = (0.1, 0.0)  # (v, omega): the paper's v_T, driving straight
# The formation position error (m) below which "converged" holds when no tolerance is given.
DEFAULT_CONVERGED_TOLERANCE = 0.05

# expect metrics: dimension of the bound, and whether "of robot N" / "after T" apply.
METRICS: Mapping[str, tuple[str, bool]] = {
    "error": ("length", True),
    "rms_error": ("length", True),
    "lost": ("none", True),
    "collisions": ("none", True),
    "switches": ("none", True),
    "zeno": ("none", True),
    "min_distance": ("length", True),
    "min_obstacle_distance": ("length", False),
    # The formation families' measures (fctl.results.families), of a run with links.
    "displacement_error": ("length", True),
    "distance_error": ("length", True),
    "bearing_error": ("none", True),
    "centroid_drift": ("length", True),
    "scale_change": ("length", True),
    "laplacian_mode": ("length", True),
}
# Of these, the measures of a graph: a run without links has nothing to measure.
FAMILY_METRICS = ("displacement_error", "distance_error", "bearing_error", "centroid_drift", "scale_change", "laplacian_mode")
COUNT_METRICS = ("lost", "collisions", "switches", "zeno")
