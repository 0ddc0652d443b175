"""What a simulation needs, as frozen dataclasses: the one input of ``fctl.sim.simulate``.

The mission compiler builds a ``Scenario`` from text; the Python API builds one in code. All
values are SI (metres, seconds, radians). Validation happens when a value is built from a
file (``fctl.scenario.world``, ``fctl.scenario.robot``, ``fctl.dsl.check``) and again in
``Scenario.validate`` for values built in code.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from fctl.automaton.model import HybridAutomaton
from fctl.choices import (
    CSV,
    DYNAMICS,
    KINEMATIC,
    NATIVE,
    PHYSICS,
    PYBULLET,
    SIMULATORS,
    TRAJECTORY_FORMATS,
    Dynamics,
    Simulator,
    TrajectoryFormat,
)
from fctl.errors import ParameterError, did_you_mean
from fctl.scenario import timefn
from fctl.seeds import check_seed

if TYPE_CHECKING:
    from fctl.registry.sensors import SensorSpec
    from fctl.scenario.links import Links
    from fctl.scenario.robot import RobotProfile
    from fctl.scenario.world import World


@dataclass(frozen=True)
class SensorFaults:
    """Faults injected into a sensor's samples (issue: reliability).

    dropout: probability that a sample is lost (neighbour: target reported lost; obstacle:
    the ray reports no hit). stuck: (t_start, t_end) during which the sensor repeats the sample
    taken at t_start. outage: (t_start, t_end) during which every sample is lost (no random
    draw). spike_prob / spike_size: probability of an outlier sample and its size
    (m for distances, rad for bearings). delay: the measurement is this many seconds old.
    """

    dropout: float = 0.0
    stuck: tuple[float, float] | None = None
    spike_prob: float = 0.0
    spike_size: float = 0.0
    delay: float = 0.0
    # (t_start, t_end) during which every sample is lost: a sensor that fails for a while.
    outage: tuple[float, float] | None = None


@dataclass(frozen=True)
class NeighbourSensor:
    """Measures (d, beta, gamma) of the robot's target; limited range and field of view."""

    range: float = 3.0
    fov: float = math.radians(240.0)
    noise_d: float = 0.0
    noise_beta: float = 0.0
    noise_gamma: float = 0.0
    bias_d: float = 0.0
    bias_beta: float = 0.0
    # Samples per second; None: every control tick (Scenario.neighbour_rate resolves it).
    rate: float | None = None
    line_of_sight: bool = True
    # What a follower does while its target is lost: "hold" keeps the last estimate and
    # scales its speed by lost_speed_factor; "stop" commands (0, 0).
    lost_policy: Literal["hold", "stop"] = "hold"
    lost_speed_factor: float = 0.5
    # The target's (v, omega) reach the follower by communication, this many seconds late.
    comm_delay: float = 0.0
    faults: SensorFaults = field(default_factory=SensorFaults)


@dataclass(frozen=True)
class ObstacleSensor:
    """A fan of range rays; hits are fitted with a piece-wise linear contour."""

    rays: int = 16
    fov: float = math.radians(180.0)
    range: float = 1.5
    noise: float = 0.0
    # Samples per second; None: every control tick (Scenario.obstacle_rate resolves it).
    rate: float | None = None
    # Range sensors see robots too; the paper's obstacle behaviour is about the environment,
    # so by default hits on robot bodies are discarded (the ray still stops there).
    ignore_robots: bool = True
    enabled: bool = True
    faults: SensorFaults = field(default_factory=SensorFaults)


@dataclass(frozen=True)
class ConstantReference:
    v: float
    omega: float


@dataclass(frozen=True)
class ScheduleReference:
    """Piecewise-constant (v, omega): each segment (t_start, v, omega) holds until the next."""

    segments: tuple[tuple[float, float, float], ...]


@dataclass(frozen=True)
class WaypointReference:
    """Drive through points at ``speed``; heading by a saturated proportional law."""

    points: tuple[tuple[float, float], ...]
    speed: float = 0.1
    tolerance: float = 0.15
    heading_gain: float = 1.0
    loop: bool = False


@dataclass(frozen=True)
class TimeReference:
    """(v, omega) as functions of the mission time (``fctl.scenario.timefn`` trees)."""

    v: timefn.Expr
    omega: timefn.Expr


LeaderReference = ConstantReference | ScheduleReference | WaypointReference | TimeReference


@dataclass(frozen=True)
class Team:
    """Start poses (x, y, theta), the formation graph (``targets[i]`` = index, -1 = leader) and
    per-robot set-points.

    ``setpoints`` holds (robot index, parameter key, value) triples, keys as in the automaton's
    parameter table (``serial.beta0``, ``serial.d0``, ...): the paper's d_{0,i} and beta_{0,i}
    differ per robot, and such a value replaces the mode's for that robot in every mode.
    """

    poses: tuple[tuple[float, float, float], ...]
    targets: tuple[int, ...]
    setpoints: tuple[tuple[int, str, float], ...] = ()

    @property
    def size(self) -> int:
        return len(self.poses)


def chain(n: int) -> tuple[int, ...]:
    """The default formation graph: robot i follows robot i - 1."""
    return tuple(i - 1 for i in range(n))


@dataclass(frozen=True)
class Timing:
    control_rate: float = 20.0
    # Physics: 120 Hz with 20 solver iterations (issue 12; before, 240 Hz with 10). Half the
    # steps at the same cost per step (the solver stops early once its residual is small), and
    # closer to the unicycle: the diffdrive robot drifts 0.3 mm / 0.0001 rad in 30 s of straight
    # driving, against 2.2 mm / 0.0006 rad before. The drift is the solver leaving the wheel
    # motors short of their targets; 120 Hz with 10 iterations drifts 15 mm / 0.005 rad
    # (tests/sim/test_build.py measures all of it; bench/physics.py the cost).
    physics_rate: float = 120.0
    log_rate: float = 20.0
    # Collision and clearance checks; for very large teams a lower rate saves the O(N x edges)
    # distance computation at the cost of sampling contacts less often.
    check_rate: float = 20.0
    solver_iterations: int = 20


def simulator_problem(simulator: str, dynamics: str) -> str | None:
    """Why ``simulator`` cannot run ``dynamics``, or None (the checker and the scenario ask)."""
    if simulator not in SIMULATORS:
        return f"must be {' or '.join(SIMULATORS)}, got {simulator!r}"
    if simulator == NATIVE and dynamics != KINEMATIC:
        return f"native runs kinematic missions only, and this one's dynamics is {dynamics} (physics is PyBullet's)"
    return None


@dataclass(frozen=True)
class Scenario:
    """Everything one run needs. ``world`` and ``robot`` are loaded values, not paths."""

    world: World
    robot: RobotProfile
    team: Team
    reference: LeaderReference
    automaton: HybridAutomaton
    neighbour: NeighbourSensor = field(default_factory=NeighbourSensor)
    obstacle: ObstacleSensor = field(default_factory=ObstacleSensor)
    duration: float = 60.0
    seed: int = 0
    dynamics: Dynamics = PHYSICS
    # What a robot in contact does: "log" carries on (the contact is an event), "stop" stops it
    # for the rest of the run. None: "stop" in kinematic dynamics, where nothing else keeps
    # bodies apart, "log" in physics, where PyBullet's contacts do (collision_policy).
    collisions: Literal["log", "stop"] | None = None
    timing: Timing = field(default_factory=Timing)
    leader_avoids: bool = False
    name: str = "scenario"
    source: Path | None = None
    # Per robot, one entry each (a mission's ``robots 2, 4: ...``); empty: every robot has
    # ``neighbour``, ``obstacle`` and ``robot``. What stays the team's (TEAM_ONLY_FIELDS) must
    # agree with the team-wide spec.
    neighbours: tuple[NeighbourSensor, ...] = ()
    obstacles: tuple[ObstacleSensor, ...] = ()
    profiles: tuple[RobotProfile, ...] = ()
    # Registered sensors fitted besides the neighbour and obstacle sensors (``sensor gps =
    # position ...``; fctl.registry.sensors), in the order the mission gives them.
    sensors: tuple[SensorSpec, ...] = ()
    # The interaction graph of the formation families (``links``; fctl.scenario.links), None
    # without one. ``leaderless``: robot 1 runs its mode's laws like every other robot instead
    # of the leader's reference (``leader none``); its target stays the tree's root for logging.
    links: Links | None = None
    leaderless: bool = False
    # What simulates the world (``simulator native``): PyBullet, or fctl.world2d's native 2-D
    # world for kinematic runs (fctl.engine.backend.BACKENDS).
    simulator: Simulator = PYBULLET
    # The file the rows are logged to (``trajectory parquet``): trajectory.csv, or a streamed
    # trajectory.parquet (fctl.results.parquet); what is logged changes nothing of the run.
    trajectory: TrajectoryFormat = CSV

    def neighbour_specs(self) -> tuple[NeighbourSensor, ...]:
        """Each robot's neighbour sensor."""
        return self.neighbours or (self.neighbour,) * self.team.size

    def obstacle_specs(self) -> tuple[ObstacleSensor, ...]:
        """Each robot's obstacle sensor."""
        return self.obstacles or (self.obstacle,) * self.team.size

    def robot_profiles(self) -> tuple[RobotProfile, ...]:
        """Each robot's profile (its own ``limits`` applied)."""
        return self.profiles or (self.robot,) * self.team.size

    @property
    def holonomic(self) -> bool:
        """Whether some robot's drive moves sideways (its runs log a ``vy`` column)."""
        from fctl.registry.drives import get_drive

        return any(get_drive(name).holonomic for name in {p.drive for p in self.robot_profiles()})

    @property
    def mixed(self) -> bool:
        """Whether some robot has a profile of its own."""
        return any(p != self.robot for p in self.profiles)

    @property
    def collision_policy(self) -> Literal["log", "stop"]:
        """What a robot in contact does in this run: the written policy or the dynamics' default."""
        if self.collisions is not None:
            return self.collisions
        return "stop" if self.dynamics == KINEMATIC else "log"

    @property
    def neighbour_rate(self) -> float:
        """The neighbour sensor's samples per second: its own rate, or the control rate."""
        rate = self.neighbour.rate
        return self.timing.control_rate if rate is None else rate

    @property
    def obstacle_rate(self) -> float:
        """The obstacle sensor's samples per second: its own rate, or the control rate."""
        rate = self.obstacle.rate
        return self.timing.control_rate if rate is None else rate

    def validate(self) -> None:
        """Raise ParameterError for values no run could use."""
        n = self.team.size
        if not 1 <= n <= MAX_TEAM:
            raise ParameterError("team", f"must have from 1 to {MAX_TEAM} robots, got {n}")
        if len(self.team.targets) != n:
            raise ParameterError("team.targets", f"has {len(self.team.targets)} entries for {n} robots")
        roots = [i for i, t in enumerate(self.team.targets) if t < 0]
        if roots != [0]:
            raise ParameterError("team.targets", "robot 1 must be the one leader (target 0)")
        for i, t in enumerate(self.team.targets):
            if t >= n:
                raise ParameterError("team.targets", f"robot {i + 1} follows robot {t + 1}, which does not exist")
        _validate_tree(self.team.targets)
        if not (self.duration > 0 and math.isfinite(self.duration)):
            raise ParameterError("duration", f"must be a positive number of seconds, got {self.duration}")
        check_seed(self.seed)
        for name, rate in (("control_rate", self.timing.control_rate), ("physics_rate", self.timing.physics_rate), ("log_rate", self.timing.log_rate), ("check_rate", self.timing.check_rate), ("neighbour.rate", self.neighbour_rate), ("obstacle.rate", self.obstacle_rate)):
            if not (MIN_RATE <= rate <= MAX_RATE):
                raise ParameterError(name, f"must be a rate from {MIN_RATE:g} to {MAX_RATE:g} Hz, got {rate}")
        problem = timing_problem(self.duration, self.timing.control_rate, self.timing.physics_rate)
        if problem is not None:
            raise ParameterError(problem[0], problem[1])
        if self.dynamics not in DYNAMICS:
            raise ParameterError("dynamics", f"must be {' or '.join(DYNAMICS)}, got {self.dynamics!r}")
        if self.collisions not in (None, "log", "stop"):
            raise ParameterError("collisions", f"must be log or stop, got {self.collisions!r}")
        refusal = simulator_problem(self.simulator, self.dynamics)
        if refusal is not None:
            raise ParameterError("simulator", refusal)
        if self.trajectory not in TRAJECTORY_FORMATS:
            raise ParameterError("trajectory", f"must be {' or '.join(TRAJECTORY_FORMATS)}, got {self.trajectory!r}")
        for name, value in (("neighbour.range", self.neighbour.range), ("obstacle.range", self.obstacle.range)):
            if not (value > 0 and math.isfinite(value)):
                raise ParameterError(name, f"must be positive, got {value}")
        for section, faults in (("neighbour", self.neighbour.faults), ("obstacle", self.obstacle.faults)):
            _validate_faults(section, faults)
        _validate_per_robot(self)
        rays = self.obstacle.rays
        if isinstance(rays, bool) or not isinstance(rays, numbers.Integral) or not 1 <= rays <= MAX_RAYS:
            raise ParameterError("obstacle.rays", f"must be a whole number from 1 to {MAX_RAYS}, got {rays!r}")
        _validate_automaton(self.automaton)
        _validate_commands(self)
        _validate_setpoints(self.team.setpoints, n)
        if self.sensors:
            from fctl.registry.sensors import check_specs

            check_specs(self.sensors, n, MAX_RATE)
        if self.links is not None:
            _validate_links(self.links, n)
        _validate_link_laws(self)


def _validate_tree(targets: tuple[int, ...]) -> None:
    """Every follower must reach the leader: the graph is a tree rooted at robot 1. Each walk
    stops at a robot already known to reach it, so the check is O(N) however deep the tree (a
    platoons team's heads are one chain: walking every robot to the root was O(N^2))."""
    reaches = [False] * len(targets)
    for i in range(len(targets)):
        path, j = [], i
        on_path: set[int] = set()
        while j >= 0 and not reaches[j]:
            if j in on_path:
                raise ParameterError("team.targets", f"robot {i + 1} is on a cycle of the formation graph")
            on_path.add(j)
            path.append(j)
            j = targets[j]
        for k in path:
            reaches[k] = True


def _validate_links(links: Links, n: int) -> None:
    """Refuse, by field, links built in code between robots that do not exist."""
    from fctl.scenario.links import LINK_VALUES, MAX_LINKED_ROBOTS, MAX_LINKS

    if n > MAX_LINKED_ROBOTS:
        raise ParameterError("links", f"a team with links has at most {MAX_LINKED_ROBOTS} robots (its tables are (N, N)), got {n}")
    if len(links.links) > MAX_LINKS:
        raise ParameterError("links", f"has {len(links.links)} links, more than {MAX_LINKS}")
    seen: set[frozenset[int]] = set()
    for i, k in enumerate(links.links):
        where = f"links[{i}]"
        for end in (k.a, k.b):
            if isinstance(end, bool) or not isinstance(end, numbers.Integral) or not 0 <= end < n:
                raise ParameterError(where, f"links robot index {end!r}, which is not one of the {n} robots (0-based)")
        if k.a == k.b:
            raise ParameterError(where, f"links robot {k.a + 1} with itself")
        pair = frozenset((k.a, k.b))
        if pair in seen:
            raise ParameterError(where, f"links robots {k.a + 1} and {k.b + 1} a second time")
        seen.add(pair)
        for name in LINK_VALUES:
            value = getattr(k, name)
            if value is not None and not math.isfinite(value):
                raise ParameterError(f"{where}.{name}", f"must be a finite number, got {value}")
        if k.d is not None and not k.d > 0:
            raise ParameterError(f"{where}.d", f"must be positive, got {k.d}")
    if links.shape is not None:
        if len(links.shape) != n:
            raise ParameterError("links.shape", f"has {len(links.shape)} positions for {n} robots")
        if not all(math.isfinite(v) for c in links.shape for v in c):
            raise ParameterError("links.shape", "positions must be finite numbers")


def _validate_automaton(automaton: HybridAutomaton) -> None:
    """Refuse, by field, an automaton built in code that names what does not exist."""
    from fctl.registry.laws import SLOTS, RegistryError, get_law

    names = [m.name for m in automaton.modes]
    if not names:
        raise ParameterError("automaton.modes", "needs at least one mode")
    twice = sorted({x for x in names if names.count(x) > 1})
    if twice:
        raise ParameterError("automaton.modes", f"mode names must be unique, {twice[0]!r} is used twice")
    if automaton.initial not in names:
        raise ParameterError("automaton.initial", f"names mode {automaton.initial!r}, which does not exist", hint=did_you_mean(automaton.initial, names))
    for i, edge in enumerate(automaton.edges):
        for end in ("source", "target"):
            mode = getattr(edge, end)
            if mode not in names:
                raise ParameterError(f"automaton.edges[{i}].{end}", f"names mode {mode!r}, which does not exist (modes: {', '.join(names)})", hint=did_you_mean(mode, names))
    for mode in automaton.modes:
        used: dict[str, str] = {}
        for j, term in enumerate(mode.terms):
            where = f"automaton.modes[{mode.name!r}].terms[{j}]"
            try:
                law = get_law(term.behaviour)
            except RegistryError as err:
                raise ParameterError(where, err.message, hint=err.hint) from None
            unknown = [k for k, _ in term.params if k not in law.params]
            if unknown:
                raise ParameterError(f"{where}.{unknown[0]}", f"is not a parameter of the law {law.name!r} (it has {', '.join(law.params) or 'none'})", hint=did_you_mean(unknown[0], law.params))
            if law.slot in used:
                raise ParameterError(where, f"mode {mode.name!r} has two laws in the {law.slot} term of eq. (12): {used[law.slot]!r} and {law.name!r}")
            used[law.slot] = law.name
        assert set(used) <= set(SLOTS)


def _validate_commands(sc: Scenario) -> None:
    """Refuse a velocity law some robot's drive cannot realise (``fctl check`` says it with the
    law's place in the mission; a scenario built in code hears it here)."""
    from fctl.registry.commands import refusals
    from fctl.registry.drives import get_drive
    from fctl.registry.laws import get_law

    laws = [get_law(name) for name in dict.fromkeys(t.behaviour for m in sc.automaton.modes for t in m.terms)]
    if not any(law.output == "velocity" for law in laws):
        return
    drives = [get_drive(p.drive) for p in sc.robot_profiles()]
    for refusal in refusals(laws, drives, sc.leader_avoids, sc.leaderless):
        raise ParameterError("automaton", refusal.message, hint=refusal.hint)


def _validate_link_laws(sc: Scenario) -> None:
    """Refuse a formation family's law (``register_law(links=..., reads=...)``) the scenario
    cannot feed: no links, a link without the value it reads, or not exactly one sensor of the
    kind it reads with the settings it needs (``fctl check`` says it with locations)."""
    from fctl.registry.laws import get_law

    n = sc.team.size
    for name in dict.fromkeys(t.behaviour for m in sc.automaton.modes for t in m.terms):
        law = get_law(name)
        if sc.leaderless and "target" in law.needs:
            raise ParameterError("leaderless", f"law {name!r} tracks a target, and robot 1 of a leaderless team has none")
        if law.links:
            if sc.links is None:
                raise ParameterError("links", f"law {name!r} acts over the interaction graph: give the scenario links")
            for i, k in enumerate(sc.links.resolved()):
                unknown = [v for v in law.links if math.isnan(getattr(k, v))]
                if unknown:
                    raise ParameterError(f"links[{i}]", f"law {name!r} needs its {unknown[0]}, which neither the link nor the shape gives")
        if law.reads is not None:
            kind, wanted = law.reads
            specs = [s for s in sc.sensors if s.kind == kind]
            if len(specs) != 1:
                raise ParameterError("sensors", f"law {name!r} reads one {kind!r} sensor; the scenario fits {len(specs)}")
            values = specs[0].values(n)
            for key, want in wanted.items():
                if not (values[key] == want).all():
                    raise ParameterError(f"{specs[0].name}.{key}", f"law {name!r} needs {key}={want} on every robot")


# Fields every robot's sensor shares with the team's (one schedule, one fan, one delay line).
TEAM_ONLY_FIELDS: dict[str, tuple[str, ...]] = {
    "neighbours": ("rate", "line_of_sight", "comm_delay", "faults.delay"),
    "obstacles": ("rays", "fov", "rate", "ignore_robots", "enabled", "faults.delay"),
}


def _validate_per_robot(sc: Scenario) -> None:
    n = sc.team.size
    for name in ("neighbours", "obstacles", "profiles"):
        items = getattr(sc, name)
        if items and len(items) != n:
            raise ParameterError(name, f"has {len(items)} entries for {n} robots")
    for name, team in (("neighbours", sc.neighbour), ("obstacles", sc.obstacle)):
        for i, own in enumerate(getattr(sc, name)):
            for key in TEAM_ONLY_FIELDS[name]:
                head, _, leaf = key.partition(".")
                mine, theirs = getattr(own, head), getattr(team, head)
                if leaf:
                    mine, theirs = getattr(mine, leaf), getattr(theirs, leaf)
                if mine != theirs:
                    raise ParameterError(f"{name}[{i}].{key}", "is the team's: it must equal the team-wide sensor's")
            if not (own.range > 0 and math.isfinite(own.range)):
                raise ParameterError(f"{name}[{i}].range", f"must be positive, got {own.range}")
            _validate_faults(f"{name}[{i}]", own.faults)


def _validate_setpoints(setpoints: tuple[tuple[int, str, float], ...], n: int) -> None:
    from fctl.registry.laws import all_laws

    laws = all_laws()
    for robot, key, value in setpoints:
        law, _, param = key.partition(".")
        if not 0 <= robot < n:
            raise ParameterError("team.setpoints", f"robot index {robot} is not one of the {n} robots")
        if law not in laws or param not in laws[law].params:
            raise ParameterError("team.setpoints", f"{key!r} is not a law parameter (write law.parameter, e.g. serial.d0)")
        if not math.isfinite(value):
            raise ParameterError("team.setpoints", f"{key} of robot {robot + 1} must be finite, got {value}")


# Rates below a thousandth of a hertz are typing mistakes (a control period of over 16 min), and
# the ratios of rates stay small integers: 1e-3 to 1e5 Hz keeps every "every k-th tick" below 1e8.
MIN_RATE = 1e-3
MAX_RATE = 1e5
# Rays per obstacle fan: every tick allocates (N, rays) arrays and casts N * rays rays; a mission
# refuses more (the "rays" rule of fctl.dsl.schema), and so does a Scenario built in code.
MAX_RAYS = 1024
# Robots in a team: the mission language's limit (the "team" rule of fctl.dsl.schema) and a
# Scenario's. Everything a run allocates per robot is O(N) at this size (100,000 robots in
# the native backend, about 2 GB); what is (N, N) has its own, lower limit (links, pair sensors).
MAX_TEAM = 100_000
# Physics steps per control tick: more is a mistake that makes one tick take minutes (a
# 0.001 Hz controller over 100 kHz physics would run 1e8 physics steps per tick).
MAX_SUBSTEPS = 10_000


def timing_problem(duration: float, control_rate: float, physics_rate: float) -> tuple[str, str] | None:
    """(parameter, why) when the run's timing cannot be simulated as written, else None.

    The run has whole control ticks only; a duration that is not a whole number of control
    periods would be rounded (5 s at 0.3 Hz: 6.67 s simulated), so it is refused instead.
    """
    if not (duration > 0 and math.isfinite(duration)) or not (MIN_RATE <= control_rate <= MAX_RATE):
        return None  # reported by the range checks
    periods = duration * control_rate
    if round(periods) < 1 or abs(periods - round(periods)) > 1e-6 * max(1.0, periods):
        return (
            "duration",
            f"{duration:g} s is not a whole number of control periods (1/{control_rate:g} Hz = "
            f"{1.0 / control_rate:g} s); change the duration or rates.control",
        )
    if physics_rate / control_rate > MAX_SUBSTEPS:
        return (
            "rates.physics",
            f"{physics_rate:g} Hz is more than {MAX_SUBSTEPS} physics steps per control tick "
            f"at rates.control={control_rate:g} Hz",
        )
    return None


def _validate_faults(section: str, f: SensorFaults) -> None:
    for key, value in (("dropout", f.dropout), ("spike_prob", f.spike_prob)):
        if not 0.0 <= value <= 1.0:
            raise ParameterError(f"{section}.{key}", f"must be a probability in [0, 1], got {value}")
    for key, value in (("spike_size", f.spike_size), ("delay", f.delay)):
        if not (value >= 0.0 and math.isfinite(value)):
            raise ParameterError(f"{section}.{key}", f"must be a finite number >= 0, got {value}")
    for key, window in (("stuck", f.stuck), ("outage", f.outage)):
        if window is not None:
            start, end = window
            if not (0.0 <= start <= end and math.isfinite(end)):
                raise ParameterError(f"{section}.{key}", f"must be a window 0 <= start <= end, got {window}")
