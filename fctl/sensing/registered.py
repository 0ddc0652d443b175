"""The registered sensors a mission fits (``sensor gps = position ...``), as the kernel runs them.

``FittedSensor`` holds one instance's per-robot settings, its random stream, its sample period
and its last reading; the kernel asks it for this tick's rays and hands it the hits back. Each
instance draws from a stream of its own, derived from the run's seed and the instance's name,
so that fitting a sensor changes no other sensor's numbers (nor a run without it).
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fctl.geometry import FloatArray
from fctl.registry.sensors import Sample, SensorSetup, SensorSpec, SensorType, get_sensor
from fctl.registry.usercode import UserCodeError, call_user, read_only
from fctl.schema import TickField, sensor_field

# First entry of every registered sensor's spawn key: the kernel's own streams are the seed's
# first children (spawn keys (0,), (1,), (2,)), so these can never coincide with them.
SENSOR_STREAM = 0x5E50


def sensor_rng(seed: int, name: str) -> np.random.Generator:
    """The random stream of the sensor instance ``name`` in a run of ``seed``."""
    key = (SENSOR_STREAM, zlib.crc32(name.encode()))
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))


class SensorReadError(UserCodeError):
    """A sensor's ``rays`` or ``read`` raised or returned a reading of the wrong shape."""


class FittedSensor:
    """One sensor instance of a run: settings (N,) per robot, stream, period, last reading."""

    def __init__(self, spec: SensorSpec, geometry: Mapping[str, Any], seed: int, control_rate: float) -> None:
        self.spec = spec
        self.kind: SensorType = get_sensor(spec.kind)
        if self.kind.read is None:  # the neighbour sensor: Scenario.check refuses it first
            raise SensorReadError(f"sensor {spec.kind!r} has no instances: it is the engine's own, set in its section")
        self._read = self.kind.read
        n = len(geometry["targets"])
        self.n = n
        self.values = {k: read_only(v) for k, v in spec.values(n).items()}
        rate = float(self.values["rate"][0])  # the team's: checked to be one rate
        # 0, or not given (NaN: an obstacle instance's rate): every control tick.
        self.every = max(1, int(round(control_rate / rate))) if rate > 0.0 else 1
        self.setup = SensorSetup(n=n, period=self.every / control_rate, **geometry)
        self.fitted = np.asarray(self.values["fitted"], dtype=bool)
        self.rng = sensor_rng(seed, spec.name)
        self.memory: dict[str, Any] = {}
        self.reading: dict[str, np.ndarray] = {name: self._blank(f.per, f.flag) for name, f in self.kind.fields.items()}
        self._ray_count = 0

    def _blank(self, per: str, flag: bool) -> np.ndarray:
        shape = (self.n,) if per == "robot" else (self.n, self.n)
        return np.zeros(shape, dtype=bool) if flag else np.full(shape, np.nan)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def origin(self) -> str:
        return self.kind.origin

    def due(self, k: int) -> bool:
        return k % self.every == 0

    def rays(self, poses: FloatArray) -> tuple[FloatArray, FloatArray] | None:
        """This sample's rays, (M, 3) starts and ends, or None."""
        self._ray_count = 0
        if self.kind.rays is None:
            return None
        rays = self.kind.rays
        got = self._call("rays", None, lambda: rays(self.setup, self.values, poses))
        if got is None:
            return None
        starts, ends = (np.asarray(a, dtype=float) for a in got)
        if starts.ndim != 2 or starts.shape[1] != 3 or starts.shape != ends.shape:
            raise self._error("rays", f"must return two (M, 3) arrays, got {starts.shape} and {ends.shape}")
        self._ray_count = len(starts)
        return starts, ends

    @property
    def ray_count(self) -> int:
        """How many rays the last ``rays`` asked for."""
        return self._ray_count

    def sample(self, t: float, poses: FloatArray, hit_body: Any, hit_fraction: Any) -> None:
        """Take one sample of every robot's sensor; robots without it read NaN (flags: False)."""
        sample = Sample(
            t=t, poses=read_only(poses), hit_body=hit_body, hit_fraction=hit_fraction,
            rng=self.rng, previous={k: read_only(v) for k, v in self.reading.items()}, memory=self.memory,
        )  # fmt: skip
        got = self._call("read", t, lambda: self._read(self.setup, self.values, sample))
        self.reading = self._checked(got)

    def _checked(self, got: Any) -> dict[str, np.ndarray]:
        if not isinstance(got, Mapping):
            raise self._error("read", f"must return a mapping of field -> array, got {type(got).__name__}")
        out: dict[str, np.ndarray] = {}
        for name, f in self.kind.fields.items():
            if name not in got:
                raise self._error("read", f"returned no field {name!r} (it declares {', '.join(self.kind.fields)})")
            value = np.array(got[name], dtype=bool if f.flag else float)
            blank = self._blank(f.per, f.flag)
            if value.shape != blank.shape:
                raise self._error("read", f"field {name!r} must have shape {blank.shape}, got {value.shape}")
            if not self.fitted.all():
                value = np.where(self.fitted if f.per == "robot" else self.fitted[:, None], value, blank)
            out[name] = value
        return out

    def _call(self, what: str, t: float | None, call: Any) -> Any:
        try:
            return call_user(self, f"{what}()", t, call, kind="sensor")  # type: ignore[arg-type]
        except UserCodeError as err:
            raise SensorReadError(err.message, err.detail) from err.__cause__

    def _error(self, what: str, problem: str) -> SensorReadError:
        return SensorReadError(f"{what}() of sensor {self.spec.kind!r} ({self.origin}), fitted as {self.name!r}: {problem}")

    def fields(self) -> dict[str, np.ndarray]:
        """The last reading under qualified names (``gps.x``)."""
        return {f"{self.name}.{k}": v for k, v in self.reading.items()}


def sensor_fields(fitted: Sequence[FittedSensor]) -> tuple[TickField, ...]:
    """The tick-state fields (``fctl.schema``) of the fitted sensors, from their registrations:
    in the mission's order of sensors and each sensor's order of fields."""
    return tuple(
        sensor_field(f"{s.name}.{k}", f.dim, flag=f.flag, per=f.per, csv=f.csv, doc=f.doc)
        for s in fitted
        for k, f in s.kind.fields.items()
    )


def logged_fields(fitted: Sequence[FittedSensor]) -> list[str]:
    """The qualified names of the fields ``trajectory.csv`` has a column of, in the mission's
    order of sensors and each sensor's order of fields."""
    return [f.column for f in sensor_fields(fitted) if f.column is not None]


def fit_sensors(specs: Sequence[SensorSpec], geometry: Mapping[str, Any], seed: int, control_rate: float) -> list[FittedSensor]:
    return [FittedSensor(s, geometry, seed, control_rate) for s in specs]
