"""The law registry: every control law a mode may use, the paper's and a user's alike.

A law is a pure, vectorised function ``command(x: LawInputs, p) -> (v, omega)`` (or
``(v, omega, singular)``) over all N robots: ``x`` holds what each robot's sensors gave this
tick, ``p`` maps each of the law's parameter names to an (N,) array (each robot's value in its
current mode, ramps already evaluated). It must not loop over robots, touch PyBullet or keep
state between calls. A law registered with ``command="velocity"`` returns (vx, vy), a velocity
of the robot's reference point, instead (``register_law``). A user's law gets read-only views
of the engine's arrays (a write raises), and a non-finite command for a robot it drives ends
the run (``fctl.engine.laws``).

``slot`` says which term of eq. (12) the law plays when a mode blends several laws:
``"avoid"`` (f_OA), ``"serial"`` (f_ST) or ``"parallel"`` (f_PT); a mode holds at most one law
per slot. ``blendable=False`` laws must be alone in their mode. ``setpoint=True`` means the
law's ``d0`` and ``beta0`` parameters (both required) are the follower's formation set-point
(used by the ``converged`` guard, the logged error and the checks). ``error`` says what the
formation error of a robot under any other tracking law is (``ErrorMeasure``): the mission's
serial ``d0``/``beta0`` (the default), the law's own set-point computed from its parameters, or
none. ``needs`` names the measurements it
reads: ``target`` (d, beta, gamma of its target and the target's communicated motion),
``obstacle`` (rays, alpha), ``neighbours`` (every robot in sensor range; costs O(N^2) per tick,
so it is only computed when a law or a caller asks for it).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from fctl.registry.table import Registry, RegistryError
from fctl.registry.usercode import read_only as _read_only
from fctl.scenario.links import LINK_VALUES, LinkTable
from fctl.schema import TickFields

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
Slot = Literal["avoid", "serial", "parallel"]
SLOTS: tuple[Slot, ...] = ("avoid", "serial", "parallel")
# What a law returns: (v, omega) in the robot's frame, or a velocity (vx, vy) of the robot's
# reference point (``fctl.registry.drives.COMMANDS``), in the robot's or the world frame.
CommandKind = Literal["unicycle", "velocity"]
Frame = Literal["body", "world"]
FRAMES: tuple[Frame, ...] = ("body", "world")
NEEDS = frozenset({"target", "obstacle", "neighbours"})


@dataclass(frozen=True)
class Param:
    """One law parameter: its default (SI), dimension, allowed range and meaning.

    ``dim`` is a dimension of ``fctl.dsl.units`` (``length``, ``angle``, ``time``, ``speed``,
    ``rate`` ... or ``none``) and ``rule`` a range rule of ``fctl.dsl.schema.RULES``
    (``any``, ``positive``, ``nonnegative``, ``fraction`` ...). ``ramp``: whether a mission may
    write it as a ramp ``a -> b over T``. ``recorded_at_default``: whether summary.json lists
    it when it has its default; a parameter added to a law after runs of it were recorded, whose
    default keeps the law as it was, says False, so those runs' records stay byte-identical.
    """

    default: float
    dim: str = "none"
    rule: str = "any"
    doc: str = ""
    ramp: bool = True
    recorded_at_default: bool = True


@dataclass(frozen=True)
class NeighbourList:
    """Every other robot a robot's neighbour sensor sees this tick, padded to K columns: N - 1
    below ``fctl.sensing.grid.GRID_FROM`` robots, the most robots any robot sees at or above it
    (so that a swarm's list stays O(N * neighbours)); entries are in increasing id per row.

    ``ids`` are robot indices (0-based, -1 in padding), ``mask`` marks real entries; d, beta,
    gamma are measured like the target's (range, field of view, line of sight, noise).
    """

    ids: NDArray[np.int64]  # (N, K)
    d: FloatArray  # (N, K)
    beta: FloatArray
    gamma: FloatArray
    mask: BoolArray


# The readings of a run without registered sensors: one empty, read-only mapping.
NOTHING_SENSED: Mapping[str, np.ndarray] = MappingProxyType({})
NO_KINDS: Mapping[str, str] = MappingProxyType({})


@dataclass(slots=True)
class LawInputs:
    """What every robot measured this tick: arrays over the N robots (the leader included).

    Shared by every law of the tick: read it, never write into it. (Not frozen: a frozen
    dataclass costs four times as much to build, once per tick.)"""

    t: float
    dt: float
    d: FloatArray  # target distance (held while lost)
    beta: FloatArray  # target bearing in the robot's frame
    gamma: FloatArray  # target heading relative to the robot's
    lost: BoolArray
    v_target: FloatArray  # the target's communicated (v, omega)
    omega_target: FloatArray
    alpha: FloatArray  # eq. (11)'s angle to the nearest obstacle contour, [0, 2 pi)
    contour_seen: BoolArray
    obstacle_ranges: FloatArray  # (N, R) from the sensor, the sensor's range where no hit
    obstacle_hit: BoolArray  # (N, R)
    ray_angles: FloatArray  # (R,) in the robot's frame
    neighbours: NeighbourList | None = None  # only when a law or the caller needs it
    # The registered sensors' readings by qualified field name (``gps.x``; fctl.registry.sensors):
    # (N,) or (N, N) arrays, NaN where a robot measured nothing.
    sensed: Mapping[str, np.ndarray] = field(default_factory=lambda: NOTHING_SENSED)
    # The interaction graph (``links``; fctl.scenario.links.LinkTable), None without one.
    links: LinkTable | None = None
    # Each registered sensor kind fitted exactly once -> its instance's name (``relpos`` ->
    # ``mocap``): how a law declared with ``reads=`` finds its readings (``reading``).
    sensor_kinds: Mapping[str, str] = field(default_factory=lambda: NO_KINDS)
    # The whole tick's state (fctl.schema's fields): read it through ``field``.
    state: TickFields | None = None

    def field(self, name: str) -> np.ndarray:
        """Any field of the tick's state by its schema name (``obstacle_seen``, ``gps.x``;
        ``fctl.schema.table()`` lists them), read-only; a field the tick fills later
        (the applied commands) raises KeyError saying so."""
        return tick_field(self.state, name)

    def reading(self, kind: str, name: str) -> np.ndarray:
        """The field ``name`` of the one sensor of ``kind`` the team carries (``fctl check``
        makes sure a law declared with ``reads=(kind, ...)`` has one)."""
        return self.sensed[f"{self.sensor_kinds[kind]}.{name}"]

    def graph(self) -> LinkTable:
        """The interaction graph, for a law declared with ``links=`` (``fctl check`` and
        ``Scenario.validate`` refuse such a law in a run without links)."""
        if self.links is None:
            raise ValueError("this run has no links: a law declared with links= needs the mission's interaction graph")
        return self.links


def tick_field(state: TickFields | None, name: str) -> np.ndarray:
    """``state[name]`` as a read-only view (the laws' and events' ``field``)."""
    if state is None:
        raise KeyError(f"{name!r}: these inputs were built without a tick state")
    return _read_only(state[name])


def read_only_inputs(x: LawInputs) -> LawInputs:
    """``x`` with every array a read-only view: what a user's law gets, so that a law writing
    into its inputs raises instead of changing the engine's readings (and trajectory.csv)."""
    nb = x.neighbours
    return LawInputs(
        t=x.t,
        dt=x.dt,
        d=_read_only(x.d),
        beta=_read_only(x.beta),
        gamma=_read_only(x.gamma),
        lost=_read_only(x.lost),
        v_target=_read_only(x.v_target),
        omega_target=_read_only(x.omega_target),
        alpha=_read_only(x.alpha),
        contour_seen=_read_only(x.contour_seen),
        obstacle_ranges=_read_only(x.obstacle_ranges),
        obstacle_hit=_read_only(x.obstacle_hit),
        ray_angles=_read_only(x.ray_angles),
        neighbours=None if nb is None else NeighbourList(
            ids=_read_only(nb.ids), d=_read_only(nb.d), beta=_read_only(nb.beta),
            gamma=_read_only(nb.gamma), mask=_read_only(nb.mask),
        ),
        sensed=MappingProxyType({k: _read_only(v) for k, v in x.sensed.items()}) if x.sensed else NOTHING_SENSED,
        links=x.links,  # already read-only (LinkTable)
        sensor_kinds=x.sensor_kinds,
        state=x.state,  # read through field(): read-only views
    )  # fmt: skip


LawCommand = tuple[FloatArray, FloatArray] | tuple[FloatArray, FloatArray, BoolArray]
LawFunction = Callable[[LawInputs, Mapping[str, FloatArray]], LawCommand]
# A law's own set-point from its parameters (each an (N,) array): (d0, beta0), each (N,) or a
# scalar. The error of a robot under the law is then measured as under a set-point law.
SetPointFunction = Callable[[Mapping[str, FloatArray]], tuple[Any, Any]]
# What the formation error of a robot under a law means (see ``register_law``).
ErrorMeasure = Literal["mission"] | SetPointFunction | None


@dataclass(frozen=True)
class Law:
    name: str
    command: LawFunction
    params: Mapping[str, Param]
    slot: Slot = "serial"
    blendable: bool = True
    setpoint: bool = False
    needs: frozenset[str] = frozenset({"target"})
    doc: str = ""
    origin: str = ""  # module or file that registered it, for messages
    builtin: bool = False
    defaults: Mapping[str, float] = field(default_factory=dict)
    error: ErrorMeasure = "mission"
    # Static checks of a mode using the law (the paper's theorems for its laws): called by
    # ``fctl check`` with a view of the term (``fctl.dsl.check_modes.TermCheck``).
    check: Callable[[Any], None] | None = None
    # What ``command`` returns (see ``register_law``): named ``output`` because ``command`` is
    # the function itself.
    output: CommandKind = "unicycle"
    frame: Frame = "body"
    # A link law: the values it reads of every link (``LINK_VALUES``); () for a law of the tree.
    links: tuple[str, ...] = ()
    # The registered sensor it reads: (kind, settings it requires), e.g. ("relpos", {"frame":
    # "world"}); None: it reads only the paper's sensors.
    reads: tuple[str, Mapping[str, Any]] | None = None
    # Each robot's command reads only that robot's own row of the inputs: what lets a group of
    # runs share one kernel call (``fctl.engine.stacked``); see ``register_law``.
    own_rows: bool = False
    # The compiled decide has its twin (fctl.controllers.compiled.OPCODES): see ``register_law``.
    compilable: bool = False

    @property
    def outputs(self) -> tuple[str, str]:
        """The names of the two numbers the law returns, for messages."""
        return ("vx", "vy") if self.output == "velocity" else ("v", "omega")

    def evaluate(
        self, x: LawInputs, values: Mapping[str, FloatArray]
    ) -> tuple[FloatArray, FloatArray, BoolArray | None]:
        """The law's commands ((v, omega), or (vx, vy) for a velocity law), checked for shape;
        a user's mistake names the law."""
        out = self.command(x, values)
        a, b = self.outputs
        if not isinstance(out, tuple) or len(out) not in (2, 3):
            raise TypeError(f"law {self.name!r} must return ({a}, {b}) or ({a}, {b}, singular)")
        n = len(x.d)
        v = _per_robot(out[0], n, float, self.name, a)
        w = _per_robot(out[1], n, float, self.name, b)
        singular = None if len(out) == 2 else _per_robot(out[2], n, bool, self.name, "singular")
        return v, w, singular


def _per_robot(value: Any, n: int, dtype: type, law: str, what: str) -> np.ndarray:
    """A law's output as an (N,) array; a scalar is every robot's value."""
    if isinstance(value, np.ndarray) and value.shape == (n,) and value.dtype == dtype:
        return value  # the common case, and the hot path: no copy
    arr: np.ndarray = np.asarray(value, dtype=dtype)
    if arr.shape not in ((), (n,)):
        raise TypeError(f"law {law!r} returned {what} of shape {arr.shape} for {n} robots")
    return np.broadcast_to(arr, (n,))


BUILTIN_PACKAGE = "fctl.controllers"
_LAWS: Registry[Law] = Registry("law", BUILTIN_PACKAGE)

NAME_PATTERN = "a letter or _ followed by letters, digits or _"


def valid_name(name: str) -> bool:
    """Whether ``name`` can be written in a mission: a letter or _, then letters, digits, _."""
    return (
        bool(name)
        and name.isascii()
        and (name[0].isalpha() or name[0] == "_")
        and all(c.isalnum() or c == "_" for c in name)
    )


def register_law(
    name: str,
    *,
    params: Mapping[str, Param] | None = None,
    slot: Slot = "serial",
    blendable: bool = True,
    setpoint: bool = False,
    needs: frozenset[str] | set[str] | tuple[str, ...] = ("target",),
    doc: str = "",
    check: Callable[[Any], None] | None = None,
    error: ErrorMeasure = "mission",
    command: CommandKind = "unicycle",
    frame: Frame = "body",
    links: tuple[str, ...] = (),
    reads: tuple[str, Mapping[str, Any]] | None = None,
    own_rows: bool = False,
    compilable: bool = False,
) -> Callable[[LawFunction], LawFunction]:
    """Decorator registering ``fn`` as the law ``name``; a name is registered once only.

    ``command``: what ``fn`` returns. ``"unicycle"`` (the default): (v, omega), the robot's
    forward speed and turn rate. ``"velocity"``: (vx, vy), the velocity of the robot's reference
    point in ``frame`` (``"body"``: x ahead, y to the left; ``"world"``), which each robot's
    drive realises by its own rule (``fctl.registry.drives``: an omni base directly, a
    differential drive through its off-axis point, a car refuses it at ``fctl check``).

    ``check(term)``, optional: static checks ``fctl check`` runs on every mode using the law
    (``term.values(name)``, ``term.ctx.segments``, ``term.warning(code, message, hint)``).

    ``setpoint=True``: the law's ``d0`` and ``beta0`` parameters are the set-point its robots'
    formation error (errors.png, results.csv, summary.json's ``final_errors``, ``converged``,
    ``expect error``) is measured against. For a tracking law without them, ``error`` says what
    that error means: ``"mission"`` (the default) measures it against the mission's serial
    ``d0``/``beta0``, which is meaningful only for a law holding that offset; a function
    ``error(p) -> (d0, beta0)`` gives the set-point the law holds from its parameters; ``None``
    says the law has no formation error: its robots log NaN set-points, their errors are left
    out of every metric and ``converged`` never fires for them.

    ``links``: the law acts over the mission's interaction graph (``links``; a formation
    family's law) and reads these values of every link (``LINK_VALUES``) from
    ``x.links``; ``fctl check`` refuses the law without links or with a link whose value is
    unknown. ``reads=(kind, settings)``: the law reads the one registered sensor of ``kind``
    (``x.reading(kind, field)``), which must have these settings; ``fctl check`` refuses a
    mission without exactly one such sensor.

    ``own_rows=True`` promises that robot i's command is a function of row i of the inputs
    and parameters alone (elementwise over robots, no sum, sort or pick across rows, no state
    kept between calls). Runs of a group whose laws all promise it share one kernel call over
    all their robots (``fctl.engine.stacked``), each still bit-identical to the run alone; a
    law that does not (the default) makes its group step each run in turn. A law over the
    interaction graph (``links``) reads other robots' rows and cannot promise it.

    ``compilable=True`` is for the built-in laws with a compiled twin only
    (``fctl.controllers.compiled.OPCODES``): with the numba twins on, a mode table whose laws all
    say it computes its laws, eq. (12)'s blend and the singular flags in one compiled call
    (``fctl.fast.decide``), bit for bit the Python path's result. A user's law keeps the
    Python path.
    """

    def decorate(fn: LawFunction) -> LawFunction:
        origin, builtin = _LAWS.origin_of(fn)
        _check_declaration(name, params or {}, slot, needs)
        _check_command(name, command, frame)
        _check_links(name, links, reads)
        if not isinstance(own_rows, bool) or (own_rows and links):
            raise RegistryError(f"law {name!r}: own_rows must be True or False, and False for a law over links, got {own_rows!r}")
        if compilable is not False:
            from fctl.controllers.compiled import OPCODES  # the compiled decide's table (no numba)

            _LAWS.check_compilable(name, compilable, builtin, OPCODES, "fctl.controllers.compiled")
        _check_error_measure(name, params or {}, slot, setpoint, error, _where(fn, origin))
        _LAWS.check_free(name, origin, builtin)
        if not builtin and _is_keyword(name):
            raise RegistryError(f"{name!r} is a keyword of the mission language and cannot name a law")
        table = dict(params or {})
        _LAWS.put(name, Law(
            name=name,
            command=fn,
            params=table,
            slot=slot,
            blendable=blendable,
            setpoint=setpoint,
            needs=frozenset(needs),
            doc=doc or (fn.__doc__ or "").strip().split("\n")[0],
            origin=origin,
            builtin=builtin,
            defaults={k: float(p.default) for k, p in table.items()},
            check=check,
            error=error,
            output=command,
            frame=frame,
            links=tuple(links),
            reads=None if reads is None else (reads[0], MappingProxyType(dict(reads[1]))),
            own_rows=own_rows,
            compilable=compilable,
        ))  # fmt: skip
        return fn

    return decorate


def _check_declaration(
    name: str, params: Mapping[str, Param], slot: str, needs: Any
) -> None:
    if not isinstance(name, str) or not valid_name(name):
        raise RegistryError(f"a law name must be {NAME_PATTERN}, got {name!r}")
    if slot not in SLOTS:
        raise RegistryError(f"law {name!r}: slot must be one of {', '.join(SLOTS)}, got {slot!r}")
    unknown = set(needs) - NEEDS
    if unknown:
        raise RegistryError(f"law {name!r}: unknown needs {sorted(unknown)}; known: {sorted(NEEDS)}")
    for pname, p in params.items():
        if not valid_name(pname):
            raise RegistryError(f"law {name!r}: parameter name must be {NAME_PATTERN}, got {pname!r}")
        if not isinstance(p, Param):
            raise RegistryError(f"law {name!r}: parameter {pname!r} must be declared with Param(...)")
        if not math.isfinite(float(p.default)):
            raise RegistryError(f"law {name!r}: parameter {pname!r} needs a finite default")


def _check_command(name: str, command: Any, frame: Any) -> None:
    if command not in ("unicycle", "velocity"):
        raise RegistryError(f"law {name!r}: command must be 'unicycle' or 'velocity', got {command!r}")
    if frame not in FRAMES:
        raise RegistryError(f"law {name!r}: frame must be one of {', '.join(FRAMES)}, got {frame!r}")
    if command == "unicycle" and frame != "body":
        raise RegistryError(f"law {name!r}: a unicycle command (v, omega) is always in the robot's frame; frame='world' is for command='velocity'")


def _check_links(name: str, links: Any, reads: Any) -> None:
    unknown = [v for v in links if v not in LINK_VALUES]
    if unknown:
        raise RegistryError(f"law {name!r}: links names {unknown[0]!r}; a link has {', '.join(LINK_VALUES)}")
    if reads is not None and not (isinstance(reads, tuple) and len(reads) == 2 and isinstance(reads[0], str) and isinstance(reads[1], Mapping)):
        raise RegistryError(f"law {name!r}: reads must be (sensor kind, {{setting: value}}), got {reads!r}")


def _check_error_measure(
    name: str, params: Mapping[str, Param], slot: str, setpoint: bool, error: Any, where: str
) -> None:
    """Refuse a set-point or error measure the engine could not evaluate, before any run."""
    if setpoint:
        missing = [p for p in ("d0", "beta0") if p not in params]
        if missing:
            raise RegistryError(
                f"{where}: law {name!r} is registered with setpoint=True but has no parameter "
                f"{' or '.join(repr(p) for p in missing)}",
                hint="declare d0=Param(..., 'length') and beta0=Param(..., 'angle'), or give "
                "error=... instead of setpoint=True",
            )
        if error != "mission":
            raise RegistryError(
                f"{where}: law {name!r}: a set-point law's error is measured against its own "
                "d0 and beta0; give setpoint=True or error=..., not both"
            )
    if error == "mission" and isinstance(error, str):
        return
    if error is not None and not callable(error):
        raise RegistryError(
            f"{where}: law {name!r}: error must be 'mission', None or a function "
            f"p -> (d0, beta0), got {error!r}"
        )
    if slot == "avoid":
        raise RegistryError(
            f"{where}: law {name!r}: only a tracking law (slot 'serial' or 'parallel') states "
            "what its robots' formation error is; an avoidance law's error is its mode's"
        )


def _where(fn: Callable[..., Any], origin: str) -> str:
    """``file:line`` of a law's definition, for messages that point at the user's code."""
    code = getattr(fn, "__code__", None)
    return f"{origin}:{code.co_firstlineno}" if code is not None else origin


def _is_keyword(name: str) -> bool:
    from fctl.dsl.parse import reserved_words  # the language sits above the registry

    return name in reserved_words() and name not in _LAWS


def get_law(name: str) -> Law:
    return _LAWS.get(name)


def law_names() -> list[str]:
    return _LAWS.names()


def all_laws() -> Mapping[str, Law]:
    return _LAWS.all()


def unregister_law(name: str) -> None:
    """Remove a user's law (tests and notebooks re-registering one); built-ins stay."""
    _LAWS.unregister(name)
