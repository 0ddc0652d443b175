"""The mission syntax tree: frozen dataclasses, one per construct of ``mission.lark``.

Every node carries the ``Span`` it was parsed from. Spans (and the ``origin`` of a value that a
``--set`` override or a sweep put there) take no part in equality, so two trees compare equal
when they say the same thing: ``parse_mission(format_mission(tree)) == tree``.

Numbers are kept as written (magnitude and unit); ``fctl.dsl.units`` converts them to SI when
the mission is checked and compiled. Sugar is resolved by the parser (``at 30s`` is
``time >= 30s``; ``expect converged within 0.1 by 30s`` is ``expect error < 0.1 after 30s``),
so the tree has one node for one meaning.

Typical use::

    mission = parse_mission(text, "fig7.mission")
    for stmt in mission.statements:
        if isinstance(stmt, Chain):
            print([phase.body for phase in stmt.phases])
    print(dump(mission))        # indented text, as in tests/golden/
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from fctl.errors import Span
from fctl.scenario import timefn

# The span of nodes made in code (by overrides, sweeps or tests), not parsed from a file.
GENERATED = Span("<generated>", 1, 1)


@dataclass(frozen=True)
class Node:
    """Base of every node: where it came from, ignored by ``==``."""

    span: Span = field(default=GENERATED, compare=False, repr=False, kw_only=True)
    # Set on values that replaced the file's: "--set k=0.7" or "sweep k". Messages quote it.
    origin: str = field(default="", compare=False, repr=False, kw_only=True)


# ---- values ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Quantity(Node):
    """A number as written: ``magnitude`` in ``unit`` ("" for SI)."""

    magnitude: float
    unit: str = ""


@dataclass(frozen=True)
class Word(Node):
    """A bare word used as a value: ``hold``, ``on``, ``empty``."""

    text: str


@dataclass(frozen=True)
class Text(Node):
    """A quoted string (a path or a name with spaces), without its quotes."""

    text: str


@dataclass(frozen=True)
class Point(Node):
    """``(x, y)`` or ``(x, y, heading)``."""

    items: tuple[Quantity, ...]


@dataclass(frozen=True)
class Interval(Node):
    """``low..high``, e.g. the time window of a stuck sensor."""

    low: Quantity
    high: Quantity


@dataclass(frozen=True)
class RampValue(Node):
    """``start -> end over duration``: a parameter moved on entering its mode."""

    start: Quantity
    end: Quantity
    over: Quantity


@dataclass(frozen=True)
class Expression(Node):
    """A function of the mission time: ``0.3*sin(0.1*t)`` (``fctl.scenario.timefn``).

    Its numbers are already SI (a unit only scales its number); each keeps its text for
    the formatter.
    """

    fn: timefn.Expr


Value = Quantity | Word | Text | Point | Interval | RampValue | Expression


@dataclass(frozen=True)
class Param(Node):
    """``name=value``."""

    name: str
    value: Value


# ---- the setting ----------------------------------------------------------------------------


@dataclass(frozen=True)
class UseStmt(Node):
    """``use "laws/pursuit.py"`` (a file, ``kind="file"``) or ``use pkg.module`` (``"module"``).

    A module name may also be an entry point of the group ``fctl.plugins``.
    """

    ref: str
    kind: str = "file"


@dataclass(frozen=True)
class MissionName(Node):
    name: str


@dataclass(frozen=True)
class WorldRef(Node):
    """``world NAME`` (a file in worlds/) or ``world "path"`` (relative to the mission)."""

    ref: str


@dataclass(frozen=True)
class RobotRef(Node):
    """``robot NAME`` (a profile in robots/) or ``robot "path"``."""

    ref: str


@dataclass(frozen=True)
class Layout(Node):
    """``line|column|grid|platoons|relative`` with parameters (spacing, heading, origin, ...)."""

    shape: str
    params: tuple[Param, ...] = ()


@dataclass(frozen=True)
class PoseList(Node):
    """``at (x, y[, heading]), ...``: one pose per robot."""

    poses: tuple[Point, ...]


@dataclass(frozen=True)
class StartList(Node):
    """``starts a, b, c``: named start poses of the world."""

    names: tuple[Word, ...]


Placement = Layout | PoseList | StartList


@dataclass(frozen=True)
class TeamStmt(Node):
    count: Quantity | None
    placement: Placement | None = None


@dataclass(frozen=True)
class Link(Node):
    """``follower -> target [d0=.. beta0=..]`` (robot ids count from 1).

    ``params``: the follower's own set-point on this link, for every set-point law.
    """

    follower: Quantity
    target: Quantity
    params: tuple[Param, ...] = ()


@dataclass(frozen=True)
class FollowsStmt(Node):
    """``follows 3 -> 1, 4 -> 3 [shared=on]``: the formation graph, and what it means."""

    links: tuple[Link, ...]
    params: tuple[Param, ...] = ()


@dataclass(frozen=True)
class GraphLink(Node):
    """``a-b [dx=.. dy=.. d=.. bearing=..]``: an undirected link of the interaction graph
    (robot ids count from 1), with what it asks of its two robots."""

    a: Quantity
    b: Quantity
    params: tuple[Param, ...] = ()


@dataclass(frozen=True)
class LinksStmt(Node):
    """The interaction graph: ``links 1-2, 2-3`` (``links``), or a named graph (``graph``:
    ``ring``, ``complete``, or ``within`` with its ``radius``) whose ``params`` apply to
    every link: ``links ring d=1``."""

    links: tuple[GraphLink, ...] = ()
    graph: Word | None = None
    radius: Quantity | None = None
    params: tuple[Param, ...] = ()


@dataclass(frozen=True)
class ShapeStmt(Node):
    """``shape at (x, y), ...``: the desired position of each robot (one point per robot)."""

    points: tuple[Point, ...]


@dataclass(frozen=True)
class StartStmt(Node):
    """``start 3 from 2 d=0.8 beta=30deg gamma=0``: robot 3 placed relative to robot 2.

    ``source`` is None when the mission leaves it to the robot's target.
    """

    robot: Quantity
    source: Quantity | None
    params: tuple[Param, ...]
    # The word written before ``source``: the checker refuses anything but ``from``.
    joiner: Word | None = None


@dataclass(frozen=True)
class RobotId(Node):
    """One robot (``3``) or a range of them (``2..5``, both ends included)."""

    low: Quantity
    high: Quantity | None = None


@dataclass(frozen=True)
class RobotsStmt(Node):
    """``robots 2, 4..5: CLAUSE``: settings of some robots only.

    ``kind``: ``law`` (``serial k=1``: ``head`` names the law, or a sensor instance:
    ``gps noise=0.1``), ``params`` (``k=1``: every
    law parameter of the name), ``section`` (``neighbour range=2``: ``head`` names the
    section) or ``profile`` (``profile ideal``: ``ref`` names the robot profile).
    """

    robots: tuple[RobotId, ...]
    kind: str
    head: str = ""
    params: tuple[Param, ...] = ()
    ref: str = ""


@dataclass(frozen=True)
class LeaderSet(Node):
    """``leader v=0.1 omega=0``: the constant reference (or the schedule's first segment)."""

    params: tuple[Param, ...]


@dataclass(frozen=True)
class LeaderAt(Node):
    """``leader at 25s omega=0.02``: a schedule segment from time ``time`` on."""

    time: Quantity
    params: tuple[Param, ...]


@dataclass(frozen=True)
class LeaderWaypoints(Node):
    points: tuple[Point, ...]
    params: tuple[Param, ...] = ()


@dataclass(frozen=True)
class LeaderAvoids(Node):
    pass


@dataclass(frozen=True)
class LeaderNone(Node):
    """``leader none``: a leaderless team; robot 1 runs its mode's law like the others."""


@dataclass(frozen=True)
class SectionStmt(Node):
    """``neighbour|obstacle|limits|rates|switching name=value ...``."""

    section: str
    params: tuple[Param, ...]


@dataclass(frozen=True)
class SensorStmt(Node):
    """``sensor NAME = KIND name=value ...``: an instance of a registered sensor.

    The short form ``sensor KIND ...`` is the instance named after its kind (``name`` then has
    the kind's text and span), so both forms of one meaning are one tree.
    """

    name: Word
    kind: Word
    params: tuple[Param, ...] = ()


@dataclass(frozen=True)
class Setting(Node):
    """A one-value statement: ``duration``, ``seed``, ``dynamics``, ``collisions``, ``hop_delay``."""

    name: str
    value: Value


# ---- behaviours -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Term(Node):
    """One law (a name of ``fctl.registry``) with its parameters: ``serial d0=0.8 k=0.5``."""

    behaviour: str
    params: tuple[Param, ...] = ()


@dataclass(frozen=True)
class Blend(Node):
    """``blend alpha_s=.. beta_a=.. of TERM, TERM``: eq. (12)."""

    params: tuple[Param, ...]
    terms: tuple[Term, ...]


Body = Term | Blend


@dataclass(frozen=True)
class Event(Node):
    """An atomic guard: ``kind`` names a registered event (``fctl.registry.events``).

    ``value``, ``duration`` and ``hysteresis`` are the numbers its syntax template writes in
    the slots of those names, as written (None: not written); the event says what they mean.
    """

    kind: str
    scope: str = "self"
    value: Quantity | None = None
    duration: Quantity | None = None
    hysteresis: Quantity | None = None
    field: Word | None = None  # a registered sensor's field (``gps.x``), for ``{field}`` slots


@dataclass(frozen=True)
class AllOf(Node):
    parts: tuple[Guard, ...]


@dataclass(frozen=True)
class AnyOf(Node):
    parts: tuple[Guard, ...]


@dataclass(frozen=True)
class NotG(Node):
    part: Guard


Guard = Event | AllOf | AnyOf | NotG


@dataclass(frozen=True)
class Until(Node):
    guard: Guard


@dataclass(frozen=True)
class For(Node):
    duration: Quantity


@dataclass(frozen=True)
class Phase(Node):
    """One step of a chain; ``name`` None means ``phaseN`` by its position in the file."""

    body: Body
    name: str | None = None
    dwell: Quantity | None = None
    final: bool = False
    exit: Until | For | None = None


@dataclass(frozen=True)
class Chain(Node):
    """``PHASE then PHASE then ...``."""

    phases: tuple[Phase, ...]


@dataclass(frozen=True)
class ModeStmt(Node):
    """``mode NAME: BODY [dwell T] [final]``."""

    name: str
    body: Body
    dwell: Quantity | None = None
    final: bool = False


@dataclass(frozen=True)
class EdgeStmt(Node):
    """``SOURCE -> TARGET when GUARD [priority N]``."""

    source: Word
    target: Word
    guard: Guard
    priority: Quantity | None = None


# ---- expectations and sweeps ----------------------------------------------------------------


@dataclass(frozen=True)
class ExpectNoCollision(Node):
    pass


@dataclass(frozen=True)
class ExpectComplete(Node):
    pass


@dataclass(frozen=True)
class Tolerance(Node):
    """``+- 5%`` (relative, ``percent``) or ``+- 0.001`` (absolute, in the clause's unit)."""

    value: Quantity
    percent: bool = False


@dataclass(frozen=True)
class ExpectCompare(Node):
    """``expect METRIC [of robot N] OP VALUE [+- TOL] [after T | over T1..T2]``.

    metric: error, rms_error, lost, collisions, switches, zeno, min_distance, min_obstacle_distance,
    and the formation families' displacement_error, distance_error, bearing_error,
    centroid_drift, scale_change, laplacian_mode (``laplacian mode K``: ``index`` is K).
    VALUE is a number or a function of t (``0.83*exp(-0.5*t)``); ``over T1..T2`` keeps ``after``
    as T1 and ``until`` as T2.
    """

    metric: str
    op: str
    value: Quantity | Expression
    robot: Quantity | None = None
    after: Quantity | None = None
    tolerance: Tolerance | None = None
    until: Quantity | None = None
    index: Quantity | None = None


@dataclass(frozen=True)
class ExpectDecay(Node):
    """``expect METRIC [of robot N] decays at rate R [+- TOL] over T1..T2``: the rate of a
    least-squares fit of log(METRIC) against t over the window (``fctl.dsl.expectations.Decay``)."""

    metric: str
    rate: Quantity | Expression
    start: Quantity
    end: Quantity
    robot: Quantity | None = None
    tolerance: Tolerance | None = None
    index: Quantity | None = None  # of ``laplacian mode K``


@dataclass(frozen=True)
class ExpectMode(Node):
    """``expect mode NAME at T [of robot N]``: NAME is a mode or a behaviour."""

    mode: str
    at: Quantity
    robot: Quantity | None = None


# Every kind of ``expect`` statement (for isinstance checks).
EXPECTATIONS = (ExpectNoCollision, ExpectComplete, ExpectCompare, ExpectDecay, ExpectMode)


@dataclass(frozen=True)
class SweepRange(Node):
    """``low..high [step s]``, both ends included."""

    low: Quantity
    high: Quantity
    step: Quantity | None = None


@dataclass(frozen=True)
class SweepList(Node):
    values: tuple[Quantity | Word, ...]


@dataclass(frozen=True)
class SweepParam(Node):
    """``NAME in VALUES``; NAME as for ``--set`` (``k``, ``serial.k``)."""

    name: str
    values: SweepRange | SweepList


@dataclass(frozen=True)
class SweepSeeds(Node):
    values: SweepRange | SweepList


@dataclass(frozen=True)
class SweepStmt(Node):
    items: tuple[SweepParam | SweepSeeds, ...]


Statement = (
    UseStmt
    | MissionName
    | WorldRef
    | RobotRef
    | RobotsStmt
    | TeamStmt
    | FollowsStmt
    | LinksStmt
    | ShapeStmt
    | StartStmt
    | LeaderSet
    | LeaderAt
    | LeaderWaypoints
    | LeaderAvoids
    | LeaderNone
    | SectionStmt
    | SensorStmt
    | Setting
    | Chain
    | ModeStmt
    | EdgeStmt
    | ExpectNoCollision
    | ExpectComplete
    | ExpectCompare
    | ExpectDecay
    | ExpectMode
    | SweepStmt
)


@dataclass(frozen=True)
class Mission(Node):
    """A whole file. ``source`` is its text (for error messages), not part of equality."""

    statements: tuple[Statement, ...]
    path: str = field(default="<mission>", compare=False)
    source: str = field(default="", compare=False, repr=False)

    def source_line(self, line: int) -> str | None:
        """The text of a 1-based line of the source, or None when there is no such line."""
        lines = self.source.split("\n")
        return lines[line - 1] if 1 <= line <= len(lines) else None


def dump(node: object, indent: str = "") -> str:
    """Indented text of a tree with the position of every node: the golden-file format."""
    lines: list[str] = []
    _dump(node, indent, lines, label="")
    return "\n".join(lines) + "\n"


def _dump(node: object, indent: str, lines: list[str], label: str) -> None:
    head = f"{indent}{label}"
    if isinstance(node, Node):
        where = "" if node.span is GENERATED else f" @{node.span.line}:{node.span.column}"
        simple = []
        nested = []
        for f in dataclasses.fields(node):
            if not f.compare:
                continue
            value = getattr(node, f.name)
            if isinstance(value, Node) or (
                isinstance(value, tuple) and any(isinstance(v, Node) for v in value)
            ):
                nested.append((f.name, value))
            else:
                simple.append(f"{f.name}={value!r}")
        lines.append(f"{head}{type(node).__name__}({', '.join(simple)}){where}")
        for name, value in nested:
            if isinstance(value, tuple):
                lines.append(f"{indent}  {name}:")
                for item in value:
                    _dump(item, indent + "    ", lines, label="- ")
            else:
                _dump(value, indent + "  ", lines, label=f"{name}: ")
    else:
        lines.append(f"{head}{node!r}")
