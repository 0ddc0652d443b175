"""The sensor registry: every sensor a mission may fit to its robots, built-in or a user's.

A sensor is what a robot knows of the world besides its own commands. It is registered once,
under a unique name (its *kind*), with

- ``settings``: the numbers, switches and words a mission writes after it
  (``sensor gps = position noise=0.05 rate=5Hz``), each a ``SensorSetting`` (default, dimension,
  range rule, meaning), so that the language, ``fctl check``, ``fmt``, ``--set``, per-robot
  settings (``robot 1: gps noise=0.1``) and the docs table come from the registration. Every
  sensor also has the settings of ``COMMON`` (its ``rate`` and whether a robot carries it at all);
- ``fields``: what its reading holds, each a ``Field`` (dimension, one value per robot or one per
  other robot, float or flag, whether ``trajectory.csv`` has a column of it). A field is known
  everywhere under ``<instance>.<field>`` (``gps.x``): in a law's ``x.sensed``, an event's
  ``ctx.obs.sensed``, ``Simulation.step``'s ``observation.sensed``, an env's observation and
  ``trajectory.csv``'s header;
- ``rays(setup, s, poses) -> (starts, ends)``: the rays it needs cast this sample, (M, 3) each
  (None: it casts none). The engine casts every sensor's rays in the tick's one batch;
- ``read(setup, s, sample) -> {field: array}``: the reading from the true poses and this
  sample's ray hits, drawing noise from ``sample.rng`` (the sensor's own stream from the run's
  seed, so fitting a sensor changes no other sensor's numbers). It may keep per-robot state in
  ``sample.memory`` and read its last reading in ``sample.previous``.

Every function is pure and vectorised over robots: ``s`` maps each setting to an (N,) array of
every robot's value (text settings: an array of words), ``setup`` holds the team's fixed
geometry. The kernel samples a sensor every ``every(control_rate, rate)`` ticks and holds its
last reading in between. The built-ins (``fctl.sensors``, one module each) are registered
exactly like a user's; a mission loads a user's with ``use "file.py"``. Typical use::

    register_sensor("compass", settings={"noise": SensorSetting(0.0, "angle", "nonnegative")},
                    fields={"heading": Field("angle")}, read=my_read)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from fctl.registry.laws import NAME_PATTERN, valid_name
from fctl.registry.table import Registry, RegistryError
from fctl.scenario.spec import MAX_RAYS

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
# A setting's value: a number, a switch, a word, a time window (t1, t2), or None (not given:
# the engine decides, e.g. an obstacle fan's rate, or no window).
Setting = float | bool | str | tuple[float, float] | None
RULES = ("any", "positive", "nonnegative", "fraction", "fov", "rate", "rays")
# A field's shape: one value per robot (N,), or one per robot and other robot (N, N).
PER = ("robot", "other")


@dataclass(frozen=True)
class SensorSetting:
    """One setting of a sensor: its default (a number, a switch ``True``/``False`` or a word),
    dimension (``length``, ``angle``, ``rate``, ``time`` ... for units and the docs), range rule
    (``RULES``, numbers only), the words a text setting takes, and its meaning. ``integer``: a
    whole number without unit. ``interval``: a time window ``t1..t2`` (both ends of ``dim``,
    each within ``rule``), default None (no window). A number's default may be None too: not
    given, the sensor decides (NaN in its settings' arrays). ``field``: where the value goes in
    the engine's own description of the sensor (``faults.dropout``, ``lost_policy``; the engine's
    two sensors only, ``register_sensor(..., section=True)``); empty: the setting's name."""

    default: Setting
    dim: str = "none"
    rule: str = "any"
    choices: tuple[str, ...] = ()
    integer: bool = False
    doc: str = ""
    interval: bool = False
    field: str = ""

    @property
    def kind(self) -> str:
        """How a mission writes it: ``bool``, ``choice``, ``interval``, ``integer`` or ``number``."""
        if self.interval:
            return "interval"
        if isinstance(self.default, bool):
            return "bool"
        if isinstance(self.default, str):
            return "choice"
        return "integer" if self.integer else "number"


@dataclass(frozen=True)
class Field:
    """One quantity of a sensor's reading: dimension, shape (``per``: ``robot`` (N,) or
    ``other`` (N, N), entry [i, j] what robot i measured of robot j), ``flag`` (a boolean), whether
    ``trajectory.csv`` has a column of it (``per="robot"`` only) and its meaning. Values a robot
    has not measured are NaN (never measured yet, or not seen this sample)."""

    dim: str = "none"
    per: Literal["robot", "other"] = "robot"
    flag: bool = False
    csv: bool = True
    doc: str = ""

    @property
    def logged(self) -> bool:
        return self.csv and self.per == "robot"


# The settings every sensor has. rate 0: a sample every control tick.
COMMON: Mapping[str, SensorSetting] = {
    "rate": SensorSetting(0.0, "rate", "nonnegative", doc="samples per second (0: every control tick)"),
    "fitted": SensorSetting(True, doc="the robot carries this sensor (off: its fields read NaN)"),
}


@dataclass(frozen=True)
class SensorSetup:
    """The team a sensor serves, fixed for the run: (N,) arrays of each robot's geometry.

    ``targets``: each robot's target (-1: none, the leader); ``radius``: footprint radius;
    ``mount_x``: the sensor's mount ahead of the robot's centre (the profile's neighbour mount),
    ``height`` its height; ``obstacle_x``, ``obstacle_height``: the profile's obstacle mount
    (where a ray fan looks from); ``bodies``: each robot's body id in the backend, which ray
    hits name; ``period``: seconds between two samples of the sensor.
    """

    n: int
    targets: IntArray
    radius: FloatArray
    mount_x: FloatArray
    height: FloatArray
    obstacle_x: FloatArray
    obstacle_height: FloatArray
    bodies: IntArray
    period: float


@dataclass
class Sample:
    """One sample's inputs: the time, the true poses (N, 3), what this sensor's rays hit
    (``hit_body`` -1 for nothing, ``hit_fraction`` along the ray; None without rays), its
    random stream, its last reading and the state it keeps between samples."""

    t: float
    poses: FloatArray
    hit_body: IntArray | None
    hit_fraction: FloatArray | None
    rng: np.random.Generator
    previous: Mapping[str, np.ndarray]
    memory: dict[str, Any]


Settings = Mapping[str, np.ndarray]
RaysFn = Callable[[SensorSetup, Settings, FloatArray], "tuple[FloatArray, FloatArray] | None"]
ReadFn = Callable[[SensorSetup, Settings, Sample], Mapping[str, np.ndarray]]


@dataclass(frozen=True)
class SensorType:
    name: str
    read: ReadFn | None
    settings: Mapping[str, SensorSetting]
    fields: Mapping[str, Field]
    rays: RaysFn | None = None
    doc: str = ""
    origin: str = ""
    builtin: bool = False
    section: bool = False

    def all_settings(self) -> dict[str, SensorSetting]:
        """Its own settings and the common ones (``rate``, ``fitted``) it does not declare
        itself (the engine's two sensors declare their own ``rate``)."""
        return {**self.settings, **{k: s for k, s in COMMON.items() if k not in self.settings}}

    @property
    def per_pair(self) -> bool:
        """Whether its reading has an (N, N) field (``Field(per="other")``)."""
        return any(f.per == "other" for f in self.fields.values())

    @property
    def fittable(self) -> bool:
        """Whether a ``sensor`` statement may fit an instance of it (every kind with a ``read``:
        all but the neighbour sensor, which only its section sets)."""
        return self.read is not None


BUILTIN_PACKAGE = "fctl.sensors"
_SENSORS: Registry[SensorType] = Registry("sensor", BUILTIN_PACKAGE)
# Kinds the engine models itself: their sections in the language are ``neighbour ...`` and
# ``obstacle ...`` (declared with ``section=True``: fctl.dsl.schema.SECTION_SPECS is made from
# their settings); no instance of a sensor may take these names.
RESERVED = ("neighbour", "obstacle")


def register_sensor(
    name: str,
    *,
    read: ReadFn | None,
    fields: Mapping[str, Field],
    settings: Mapping[str, SensorSetting] | None = None,
    rays: RaysFn | None = None,
    doc: str = "",
    section: bool = False,
) -> SensorType:
    """Register the sensor ``name`` (a name is registered once only; the same file loaded again
    replaces its own). Returns the registered ``SensorType``.

    ``section=True``: one of the engine's own sensors (``RESERVED``), whose settings are its
    mission section's, in the section's order, ``rate`` among them; the built-ins
    ``fctl.sensors.neighbour`` and ``fctl.sensors.obstacle`` only. Its ``read`` may be None: no
    ``sensor NAME = KIND`` instance of it, only the section.
    """
    if read is None:
        # Only the engine's own sensor may lack a read, and only its built-in module declares
        # it: the built-ins are loaded first, so that any later declaration finds it taken.
        if not section:
            raise RegistryError(f"sensor {name!r} declares no read: give read=my_read")
        _SENSORS.ensure_builtins()
        origin, builtin = f"{BUILTIN_PACKAGE}.{name}", True
    else:
        origin, builtin = _SENSORS.origin_of(read)
    table = dict(settings or {})
    _check_declaration(name, table, dict(fields), section and builtin)
    _SENSORS.check_free(name, origin, builtin)
    sensor = SensorType(name, read, table, dict(fields), rays, doc, origin, builtin, section)
    _SENSORS.put(name, sensor)
    return sensor


def _check_declaration(name: str, settings: Mapping[str, SensorSetting], fields: Mapping[str, Field], section: bool) -> None:
    if section:
        if name not in RESERVED:
            raise RegistryError(f"only the engine's own sensors ({' and '.join(RESERVED)}) are sections, not {name!r}")
    elif not isinstance(name, str) or not valid_name(name) or name in RESERVED:
        raise RegistryError(f"a sensor name must be {NAME_PATTERN} and not {' or '.join(RESERVED)}, got {name!r}")
    if not fields and not section:
        raise RegistryError(f"sensor {name!r} declares no fields: give fields={{'x': Field(...)}}")
    # A section declares its own rate (the section's) and has no 'fitted' (its own 'enabled').
    common = [k for k in COMMON if not (section and k == "rate")]
    for key, s in settings.items():
        if not valid_name(key) or key in common:
            raise RegistryError(f"sensor {name!r}: setting name must be {NAME_PATTERN} and not {', '.join(COMMON)}, got {key!r}")
        if not isinstance(s, SensorSetting):
            raise RegistryError(f"sensor {name!r}: setting {key!r} must be declared with SensorSetting(...)")
        _check_setting_declaration(name, key, s)
    for key, f in fields.items():
        if not valid_name(key):
            raise RegistryError(f"sensor {name!r}: field name must be {NAME_PATTERN}, got {key!r}")
        if not isinstance(f, Field) or f.per not in PER:
            raise RegistryError(f"sensor {name!r}: field {key!r} must be declared with Field(per='robot' or 'other')")


def _check_setting_declaration(name: str, key: str, s: SensorSetting) -> None:
    if s.rule not in RULES:
        raise RegistryError(f"sensor {name!r}: setting {key!r}: rule must be one of {', '.join(RULES)}")
    if s.kind == "choice" and s.default not in s.choices:
        raise RegistryError(f"sensor {name!r}: setting {key!r}: default {s.default!r} is not one of its choices {s.choices}")
    if s.kind == "interval" and s.default is not None and not _is_window(s.default, s.rule):
        raise RegistryError(f"sensor {name!r}: setting {key!r}: an interval's default is None or a window (t1, t2), t1 <= t2")
    if s.kind in ("number", "integer") and s.default is not None and not math.isfinite(float(s.default)):  # type: ignore[arg-type]
        raise RegistryError(f"sensor {name!r}: setting {key!r} needs a finite default (or None)")


def get_sensor(name: str) -> SensorType:
    """The sensor kind ``name``; a ``RegistryError`` with a did-you-mean for an unknown one."""
    return _SENSORS.get(name)


def sensor_names() -> list[str]:
    return _SENSORS.names()


def all_sensors() -> Mapping[str, SensorType]:
    return _SENSORS.all()


def unregister_sensor(name: str) -> None:
    """Remove a user's sensor (tests and notebooks re-registering one); built-ins stay."""
    _SENSORS.unregister(name)


# ---- a mission's sensors -----------------------------------------------------------------------

# What each range rule admits (the language's checks word the same rules for messages).
_ADMITS: Mapping[str, Callable[[float], bool]] = {
    "any": lambda x: True,
    "positive": lambda x: x > 0.0,
    "nonnegative": lambda x: x >= 0.0,
    "fraction": lambda x: 0.0 <= x <= 1.0,
    "fov": lambda x: 0.0 < x <= 2.0 * math.pi + 1e-12,
    "rate": lambda x: x > 0.0,
    "rays": lambda x: 1.0 <= x <= MAX_RAYS,
}


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _is_window(value: object, rule: str) -> bool:
    """A time window ``(t1, t2)``: two finite numbers within ``rule``, ``t1 <= t2``."""
    if not isinstance(value, tuple) or len(value) != 2 or not all(_is_number(v) for v in value):
        return False
    low, high = float(value[0]), float(value[1])
    return low <= high and _ADMITS[rule](low) and _ADMITS[rule](high)


# Robots a team with a per-pair sensor (``range``, ``bearing``, ``relpos``, a user's with an
# ``other`` field) may have: each such field is a dense (N, N) float64 reading, 8 N^2 bytes a
# sample (0.8 GB at 10,000 robots, 80 GB at 100,000), however few pairs are in range.
MAX_PAIR_ROBOTS = 10_000


def pair_limit_problem(kind: SensorType, n: int) -> str | None:
    """Why a team of ``n`` cannot carry a sensor of ``kind``, or None."""
    if not kind.per_pair or n <= MAX_PAIR_ROBOTS:
        return None
    gb = 8.0 * n * n / 1e9
    return (f"the {kind.name} sensor's reading is N x N ({gb:.0f} GB a field for {n} robots): "
            f"a team with it has at most {MAX_PAIR_ROBOTS} robots")


def check_specs(specs: Sequence[SensorSpec], n: int, max_rate: float) -> None:
    """Raise ``ParameterError`` (named ``<instance>.<setting>``) for sensors no run could fit:
    what ``fctl check`` refuses in a mission, for a ``Scenario`` built in code."""
    from fctl.errors import ParameterError

    seen: set[str] = set()
    for spec in specs:
        if not valid_name(spec.name) or spec.name in RESERVED or spec.name in seen:
            raise ParameterError("sensors", f"{spec.name!r} must be a fresh name ({NAME_PATTERN}, not {' or '.join(RESERVED)})")
        seen.add(spec.name)
        try:
            kind = get_sensor(spec.kind)
        except RegistryError as err:
            raise ParameterError(f"{spec.name}", str(err.message), hint=err.hint) from None
        if not kind.fittable:
            raise ParameterError(f"{spec.name}", f"the {spec.kind} sensor is the engine's own: it is set in Scenario.{spec.kind}, not fitted as a sensor")
        too_many = pair_limit_problem(kind, n)
        if too_many is not None:
            raise ParameterError(f"{spec.name}", too_many)
        table = kind.all_settings()
        if spec.per_robot and len(spec.per_robot) != n:
            raise ParameterError(f"{spec.name}", f"has settings for {len(spec.per_robot)} robots in a team of {n}")
        for own in (spec.settings, *spec.per_robot):
            for key, value in own.items():
                _check_setting(spec.name, key, value, table)
        team = spec.settings.get("rate")
        rates = {_rate(o.get("rate", team)) for o in spec.per_robot} or {_rate(team)}
        if len(rates) > 1:
            raise ParameterError(f"{spec.name}.rate", "is the team's: one rate for every robot")
        rate = rates.pop()
        if rate > max_rate:
            raise ParameterError(f"{spec.name}.rate", f"must be at most {max_rate:g} Hz (0: every control tick), got {rate:g}")


def _rate(value: Setting) -> float:
    # Not given (None, an obstacle instance's default): every control tick, as 0.
    return float(value) if isinstance(value, (int, float)) else 0.0


def _check_setting(instance: str, key: str, value: Setting, table: Mapping[str, SensorSetting]) -> None:
    from fctl.errors import ParameterError, did_you_mean

    where = f"{instance}.{key}"
    s = table.get(key)
    if s is None:
        raise ParameterError(where, "is not a setting of this sensor", hint=did_you_mean(key, table))
    if s.kind == "bool":
        ok = isinstance(value, (bool, np.bool_))
    elif s.kind == "choice":
        ok = value in s.choices
    elif s.kind == "interval":
        ok = value is None or _is_window(value, s.rule)
    else:
        ok = _is_number(value) and _ADMITS[s.rule](float(value))  # type: ignore[arg-type]
        ok = ok and (not s.integer or float(value) == round(float(value)))  # type: ignore[arg-type]
    if not ok:
        wanted = {"bool": "on or off", "choice": " or ".join(s.choices), "interval": f"None or a window (t1, t2), t1 <= t2 ({s.rule})"}.get(s.kind, f"a finite number ({s.rule})")
        raise ParameterError(where, f"must be {wanted}, got {value!r}")



@dataclass(frozen=True)
class SensorSpec:
    """One sensor a mission fits (``sensor gps = position noise=0.05``): its instance name, its
    kind, the team's settings (SI) and each robot's own where a mission gives some
    (``robot 1: gps noise=0.1``; empty: every robot has the team's)."""

    name: str
    kind: str
    settings: Mapping[str, Setting] = field(default_factory=dict)
    per_robot: tuple[Mapping[str, Setting], ...] = ()

    def values(self, n: int) -> dict[str, np.ndarray]:
        """Each setting as an (N,) array of every robot's value, defaults filled in; an interval
        as (N, 2) (start, end), NaN for no window; a number not given (None) NaN."""
        table = get_sensor(self.kind).all_settings()
        own = self.per_robot or ({},) * n
        out: dict[str, np.ndarray] = {}
        for key, s in table.items():
            team = self.settings.get(key, s.default)
            column = [o.get(key, team) for o in own]
            if s.kind == "interval":
                out[key] = np.array([(math.nan, math.nan) if w is None else w for w in column], dtype=float).reshape(n, 2)
            elif s.kind in ("number", "integer"):
                out[key] = np.array([math.nan if v is None else v for v in column], dtype=float)
            else:
                out[key] = np.array(column, dtype=bool if s.kind == "bool" else str)
        return out

    def field_names(self) -> list[str]:
        """The qualified names of its fields (``gps.x``), in declaration order."""
        return [f"{self.name}.{f}" for f in get_sensor(self.kind).fields]
