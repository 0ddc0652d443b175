"""The physics backend: everything a tick needs from the world simulator, behind one protocol.

The tick kernel (``fctl.engine.kernel``) is pure numpy; it asks a backend to cast rays, to
apply commands and advance one control period, and to report the robots' poses. The engine
knows backends only through these protocols: the implementation over PyBullet is
``fctl.sim.backend.PyBulletBackend``, and ``fctl.sim`` imports the engine, never the reverse.
A ``Simulation`` given no backend builds the one its scenario's ``simulator`` names in
``BACKENDS`` (``DEFAULT_BACKEND``, PyBullet's, unless the mission says ``simulator native``),
named by module and class rather than imported.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from fctl.choices import NATIVE, PYBULLET
from fctl.errors import FctlError
from fctl.geometry import FloatArray

if TYPE_CHECKING:
    from fctl.scenario.spec import Scenario


@dataclass(frozen=True)
class RayHits:
    """What a batch of rays hit: the first body of each, and how far along the ray."""

    uid: NDArray[np.int64]  # body hit, -1 for none
    fraction: NDArray[np.float64]  # hit distance as a fraction of the ray's length


class Backend(Protocol):
    """What the engine needs from a world simulator, in the order it calls it."""

    def build(self, scenario: Scenario) -> FloatArray:
        """Connect, create the world and the team; return the start poses (N, 3)."""

    @property
    def robot_ids(self) -> NDArray[np.int64]:
        """The body id of each robot, as ray hits report it."""

    def cast(self, starts: FloatArray, ends: FloatArray) -> RayHits:
        """The first body each ray hits (id -1 and fraction 1 for none)."""

    def advance(self, v: FloatArray, omega: FloatArray) -> FloatArray:
        """Apply (v, omega) for one control period; return the poses at its end. (A backend
        for holonomic drives also takes ``vy``, the lateral speeds, as a third argument.)"""

    def close(self) -> None:
        """Release the simulator; safe to call twice."""


@runtime_checkable
class StackableBackend(Backend, Protocol):
    """A backend whose runs a group may step as one team (``fctl.engine.stacked``): while
    ``stackable``, ``advance`` is a pure step of the poses followed by a write into the world,
    which ``advance_stack`` does once for every member's robots."""

    @property
    def stackable(self) -> bool:
        """Whether ``advance`` is the step ``advance_stack`` takes (kinematic integration)."""

    @staticmethod
    def advance_stack(
        members: Sequence[StackableBackend],
        poses: FloatArray,
        v: FloatArray,
        omega: FloatArray,
        dt: float,
        dead: Collection[int],
        call: Callable[..., None],
    ) -> FloatArray:
        """``advance`` of every member at once: ``poses``, ``v``, ``omega`` stack the members'
        robots in order; member m's writes go through ``call(m, fn, *args)`` (which drops a
        member whose write raised), and members in ``dead`` are left alone."""

    @staticmethod
    def cast_stack(
        members: Sequence[StackableBackend],
        starts: FloatArray,
        ends: FloatArray,
        rows: Sequence[NDArray[np.int64]],
        dead: Collection[int],
        call: Callable[..., None],
    ) -> RayHits:
        """``cast`` of every member's rays at once: ``rows[m]`` are member m's rows of the
        stacked rays, cast in member m's own world (never against another member's robots), in
        the order it casts them alone; a dead member's rays hit nothing (``cast_each``)."""


def cast_each(
    members: Sequence[Backend],
    starts: FloatArray,
    ends: FloatArray,
    rows: Sequence[NDArray[np.int64]],
    dead: Collection[int],
    call: Callable[..., None],
) -> RayHits:
    """``StackableBackend.cast_stack`` as one ``cast`` a member, through ``call(m, fn, ...)``
    (which drops a member whose cast raised): the reference every other ``cast_stack`` agrees
    with bit for bit."""
    uid = np.full(len(starts), -1, dtype=np.int64)
    fraction = np.ones(len(starts))
    for m, backend in enumerate(members):
        if m not in dead:
            call(m, _cast_into, backend, starts, ends, rows[m], uid, fraction)
    return RayHits(uid=uid, fraction=fraction)


def _cast_into(backend: Backend, starts: FloatArray, ends: FloatArray, rows: NDArray[np.int64], uid: NDArray[np.int64], fraction: FloatArray) -> None:
    got = backend.cast(starts[rows], ends[rows])
    uid[rows] = got.uid
    fraction[rows] = got.fraction


def release_scenes(scenes: Mapping[Any, Any]) -> None:
    """Let go of what the backends keep in a group's registry (``default_backend``'s
    ``scenes``) for members still to build: its owner calls this once no member will build
    again. Whatever a backend keeps there with a ``close`` method is closed (PyBullet's spare
    clients)."""
    for kept in list(scenes.values()):
        close = getattr(kept, "close", None)
        if callable(close):
            close()


# The backend a Simulation builds when given none, as "module:class" (the way Gymnasium names
# an environment's entry point), so that the engine imports no simulator.
DEFAULT_BACKEND = "fctl.sim.backend:PyBulletBackend"
# Each simulator a scenario may name (fctl.choices.SIMULATORS) -> its backend.
BACKENDS: Mapping[str, str] = MappingProxyType({
    PYBULLET: DEFAULT_BACKEND,
    NATIVE: "fctl.world2d.backend:Native2DBackend",
})


def default_backend(simulator: str = PYBULLET, scenes: dict[Any, Any] | None = None) -> Backend:
    """A new backend of ``simulator`` (``BACKENDS``; PyBullet's by default). ``scenes``: a
    group's registry of worlds its members may build into together, handed to a backend that
    has ``share`` (PyBullet's: one client for the members of one kinematic scene); the backend
    alone decides what it keeps there."""
    if simulator not in BACKENDS:
        raise FctlError(f"simulator {simulator!r}: expected one of {', '.join(BACKENDS)}")
    module, _, name = BACKENDS[simulator].partition(":")
    backend: Backend = getattr(importlib.import_module(module), name)()
    if scenes is not None and hasattr(backend, "share"):
        backend.share(scenes)
    return backend
