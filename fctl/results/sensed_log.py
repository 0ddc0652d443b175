"""What the sensors sensed: obstacle-ray hits and neighbour line-of-sight results, per cast.

An opt-in run-directory file, ``sensed.npz`` (docs/architecture.md, "The run directory"),
written by ``SensedLog`` and read by ``read_sensed``. Figures and renders draw rays ending where
they hit and line-of-sight results as they were, instead of the sensors' nominal footprints.

The tick loop hands each ray cast to the log as it happens::

    log = SensedLog(out_dir, robot_ids)          # ids of the robots, in pose order
    log.add(t, ray_starts, ray_ends, hit_fraction, los_robot_pairs)   # once per cast
    log.close()                                  # writes sensed.npz (atomically)

``ray_starts``/``ray_ends`` are the (R, 2 or 3) world points of the obstacle rays, robot-major
(every robot's fan, ``R = N * rays``), ``hit_fraction`` (R,) where each hit along its ray
(1 = nothing within range); ``los_robot_pairs`` (P, 3) rows ``(observer id, target id,
visible 0/1)`` of the neighbour sensor's line-of-sight tests.

Compactness: points are float32 (a 1000 m arena at 0.1 mm), fractions uint16 (1/65535 of a
ray, 23 um at 1.5 m), so a ray costs 18 bytes; 16 rays x 10 robots x 10 Hz x 60 s is 1.7 MB.
"""

from __future__ import annotations

import struct
import zipfile
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fctl.errors import ConfigError, ParameterError

FILE_NAME = "sensed.npz"
FORMAT_VERSION = 1
_FRACTION_SCALE = 65535.0


@dataclass(frozen=True)
class Sensed:
    """A run's sensed.npz. Casts k = 0..K-1 at times ``t``; rays of cast k are the rows
    ``ray_offset[k]:ray_offset[k+1]`` of ``start``, ``end``, ``fraction``, ``ray_robot``; its
    line-of-sight results the rows ``los_offset[k]:los_offset[k+1]`` of ``los``."""

    t: NDArray[np.float64]
    ray_offset: NDArray[np.int64]
    start: NDArray[np.float32]
    end: NDArray[np.float32]
    fraction: NDArray[np.float64]
    ray_robot: NDArray[np.int64]
    los_offset: NDArray[np.int64]
    los: NDArray[np.int64]

    def cast_at(self, time: float) -> int | None:
        """The last cast at or before ``time`` (None before the first)."""
        k = int(np.searchsorted(self.t, time + 1e-9, side="right")) - 1
        return k if k >= 0 else None

    def rays(self, k: int, robot: int | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(starts, hits) (M, 2) of cast k, of one robot or all: each ray ends where it hit."""
        lo, hi = int(self.ray_offset[k]), int(self.ray_offset[k + 1])
        s = self.start[lo:hi].astype(np.float64)
        e = self.end[lo:hi].astype(np.float64)
        f = self.fraction[lo:hi]
        if robot is not None:
            keep = self.ray_robot[lo:hi] == robot
            s, e, f = s[keep], e[keep], f[keep]
        return s, s + f[:, None] * (e - s)

    def line_of_sight(self, k: int) -> NDArray[np.int64]:
        """(P, 3) rows (observer, target, visible) of cast k."""
        return self.los[int(self.los_offset[k]) : int(self.los_offset[k + 1])]


class SensedLog:
    """Collects every cast of a run and writes ``sensed.npz`` on ``close`` (see the module)."""

    def __init__(self, out_dir: str | Path, robot_ids: Sequence[int] | None = None) -> None:
        self.path = Path(out_dir) / FILE_NAME
        self.robot_ids = None if robot_ids is None else np.asarray(robot_ids, dtype=np.int64)
        self._t: list[float] = []
        self._start: list[NDArray[np.float32]] = []
        self._end: list[NDArray[np.float32]] = []
        self._fraction: list[NDArray[np.uint16]] = []
        self._robot: list[NDArray[np.int64]] = []
        self._los: list[NDArray[np.int64]] = []
        self._closed = False

    def add(
        self,
        t: float,
        ray_starts: ArrayLike,
        ray_ends: ArrayLike,
        hit_fraction: ArrayLike,
        los_robot_pairs: ArrayLike = (),
        ray_robot: ArrayLike | None = None,
    ) -> None:
        """Log one cast at time ``t``. ``ray_robot`` (R,) names each ray's robot; by default
        the rays are split evenly over ``robot_ids`` in order (robot-major fans)."""
        if self._closed:
            raise ParameterError("sensed log", "add() after close()")
        fraction = np.asarray(hit_fraction, dtype=np.float64).reshape(-1)
        starts = np.asarray(ray_starts, dtype=np.float64)
        ends = np.asarray(ray_ends, dtype=np.float64)
        if starts.shape != ends.shape or starts.ndim != 2 or starts.shape[0] != len(fraction):
            raise ParameterError(
                "sensed log",
                f"ray starts {starts.shape}, ends {ends.shape} and {len(fraction)} hit fractions"
                " do not match: give (R, 2) or (R, 3) points and R fractions",
            )
        starts, ends = starts[:, :2], ends[:, :2]
        if self._t and t < self._t[-1]:
            raise ParameterError("sensed log", f"time went back: {t} after {self._t[-1]}")
        if ray_robot is None:
            ray_robot = self._default_robots(len(starts))
        robots = np.asarray(ray_robot, dtype=np.int64).reshape(-1)
        if len(robots) != len(starts):
            raise ParameterError("sensed log", f"{len(robots)} ray robots for {len(starts)} rays")
        los = np.asarray(los_robot_pairs, dtype=np.int64).reshape(-1, 3)
        self._t.append(float(t))
        self._start.append(starts.astype(np.float32))
        self._end.append(ends.astype(np.float32))
        clipped = np.clip(np.nan_to_num(fraction, nan=1.0), 0.0, 1.0)
        self._fraction.append(np.round(clipped * _FRACTION_SCALE).astype(np.uint16))
        self._robot.append(robots)
        self._los.append(los)

    def _default_robots(self, rays: int) -> NDArray[np.int64]:
        ids = self.robot_ids
        if ids is None or rays == 0:
            return np.zeros(rays, dtype=np.int64)
        if rays % len(ids):
            raise ParameterError(
                "sensed log", f"{rays} rays do not split evenly over {len(ids)} robots; pass ray_robot"
            )
        return np.repeat(ids, rays // len(ids))

    def close(self) -> Path:
        """Write sensed.npz (under a temporary name, then renamed); returns its path."""
        self._closed = True

        def offsets(parts: list[np.ndarray]) -> NDArray[np.int64]:
            return np.r_[0, np.cumsum([len(p) for p in parts])].astype(np.int64)

        def cat(parts: list[np.ndarray], shape: tuple[int, ...], dtype: type) -> np.ndarray:
            return np.concatenate(parts) if parts else np.zeros(shape, dtype=dtype)

        tmp = self.path.with_name(self.path.name + ".part.npz")
        np.savez_compressed(
            tmp,
            version=np.array(FORMAT_VERSION),
            t=np.asarray(self._t, dtype=np.float64),
            ray_offset=offsets(self._start),
            start=cat(self._start, (0, 2), np.float32),
            end=cat(self._end, (0, 2), np.float32),
            fraction=cat(self._fraction, (0,), np.uint16),
            ray_robot=cat(self._robot, (0,), np.int64),
            los_offset=offsets(self._los),
            los=cat(self._los, (0, 3), np.int64),
        )
        tmp.replace(self.path)
        return self.path

    def __enter__(self) -> SensedLog:
        return self

    def __exit__(self, *exc: object) -> None:
        if not self._closed:
            self.close()


def read_sensed(run_dir: str | Path) -> Sensed | None:
    """A run's sensed.npz, or None when the run has none (it is opt-in).

    Read with the hardening of the other run files (``fctl.results.files``): a symbolic link
    or a non-regular file is refused, and a file that is not this format (another kind of
    file, a truncated archive, arrays that do not fit together, NaN or huge numbers) is a
    ``ConfigError`` naming the file and the array, never a NumPy or zip traceback.
    """
    from fctl.results.files import own_file

    path = Path(run_dir) / FILE_NAME
    if not path.is_file() and not path.is_symlink():
        return None
    own_file(path)
    try:
        with path.open("rb") as fh:
            magic = fh.read(len(_ZIP_MAGIC))
        if magic != _ZIP_MAGIC:
            raise ConfigError("not an .npz archive (a zip of NumPy arrays)", path=str(path))
        with np.load(path, allow_pickle=False) as z:
            arrays = {name: _member(z, name, str(path)) for name in _MEMBERS}
    except ConfigError:
        raise
    except _UNREADABLE as exc:
        raise ConfigError(f"unreadable: {_why(exc)}", path=str(path)) from None
    return _checked(arrays, str(path))


_ZIP_MAGIC = b"PK\x03\x04"
_MEMBERS = ("version", "t", "ray_offset", "start", "end", "fraction", "ray_robot", "los_offset", "los")
_Fail = Callable[[str, str], ConfigError]
# What NumPy and zipfile raise on a damaged archive (a truncated file, a bad member header).
_UNREADABLE = (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error, struct.error)


def _why(exc: BaseException) -> str:
    # The exception's text may quote the file; its kind is enough to say what went wrong.
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    if isinstance(exc, (zipfile.BadZipFile, EOFError, zlib.error, struct.error)):
        return "a damaged or truncated archive"
    return "an array NumPy cannot read"


def _member(z: Any, name: str, where: str) -> np.ndarray:
    if name not in z.files:
        raise ConfigError("missing from the archive", path=where, key=name)
    return np.asarray(z[name])


def _checked(a: dict[str, np.ndarray], where: str) -> Sensed:
    """The arrays as a ``Sensed``, once their kinds, shapes, offsets and values fit together."""
    from fctl.results.files import MAX_MAGNITUDE

    def fail(key: str, message: str) -> ConfigError:
        return ConfigError(message, path=where, key=key)

    for name in _MEMBERS:
        kinds = "iu" if name not in ("t", "start", "end") else "iuf"
        if a[name].dtype.kind not in kinds:
            raise fail(name, f"expected {'integers' if kinds == 'iu' else 'numbers'}, got {a[name].dtype}")
    if a["version"].shape != () or int(a["version"]) != FORMAT_VERSION:
        raise fail("version", f"not sensed.npz format {FORMAT_VERSION} (the one this fctl reads)")
    t = a["t"].astype(np.float64)
    if t.ndim != 1 or not np.all(np.isfinite(t)) or np.any((t < 0) | (t > MAX_MAGNITUDE)):
        raise fail("t", f"cast times must be a list of times from 0 to {MAX_MAGNITUDE:g} s")
    if np.any(np.diff(t) < 0):
        raise fail("t", "cast times go back")
    rays = _rows(a, "start", 2, fail)
    if a["end"].shape != a["start"].shape:
        raise fail("end", f"shape {a['end'].shape} does not match start's {a['start'].shape}")
    for name in ("start", "end"):
        values = a[name].astype(np.float64)
        if not np.all(np.isfinite(values)) or np.any(np.abs(values) > MAX_MAGNITUDE):
            raise fail(name, f"points must be finite and within ±{MAX_MAGNITUDE:g} m")
    for name in ("fraction", "ray_robot"):
        if a[name].shape != (rays,):
            raise fail(name, f"expected {rays} values (one per ray), got shape {a[name].shape}")
    if np.any(a["fraction"] > _FRACTION_SCALE):
        raise fail("fraction", f"hit fractions are stored from 0 to {_FRACTION_SCALE:g}")
    _offsets(a["ray_offset"], t.size, rays, "ray_offset", fail)
    pairs = _rows(a, "los", 3, fail)
    _offsets(a["los_offset"], t.size, pairs, "los_offset", fail)
    return Sensed(
        t=t,
        ray_offset=a["ray_offset"].astype(np.int64),
        start=a["start"].astype(np.float32),
        end=a["end"].astype(np.float32),
        fraction=a["fraction"].astype(np.float64) / _FRACTION_SCALE,
        ray_robot=a["ray_robot"].astype(np.int64),
        los_offset=a["los_offset"].astype(np.int64),
        los=a["los"].astype(np.int64),
    )


def _rows(a: dict[str, np.ndarray], name: str, width: int, fail: _Fail) -> int:
    shape = a[name].shape
    if len(shape) != 2 or shape[1] != width:
        raise fail(name, f"expected (rows, {width}), got shape {shape}")
    return int(shape[0])


def _offsets(offsets: np.ndarray, casts: int, rows: int, name: str, fail: _Fail) -> None:
    """Offsets of ``casts`` casts into ``rows`` rows: 0, not decreasing, ending at ``rows``."""
    if offsets.shape != (casts + 1,):
        raise fail(name, f"expected {casts + 1} offsets (casts + 1), got shape {offsets.shape}")
    if offsets[0] != 0 or offsets[-1] != rows or np.any(np.diff(offsets.astype(np.int64)) < 0):
        raise fail(name, f"offsets must rise from 0 to {rows} (the rows they index)")
