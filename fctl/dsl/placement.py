"""Where the team starts: poses from a layout, a list or the world's named starts, and the check
that no robot starts inside an obstacle or another robot.

Layouts, with heading h and spacing s from ``origin`` (robot 1, the leader):
``line``: side by side, each next robot s to the right of the previous one (the paper's start
on the y-axis for a team heading along x; beta0 = +90deg puts each follower on its target's
right); ``column``: one behind the other; ``grid``: rows of ``columns`` robots side by side,
each row s behind the previous; ``relative``: robot 1 at ``origin`` and ``heading``, every
follower at (d, beta, gamma) from its target in the formation graph. A ``start N [from M]``
statement puts robot N at its own (d, beta, gamma) from robot M (by default its target),
whatever the layout. Both invert ``fctl.geometry.relative_state``: the run's first tick
measures exactly what was written.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from fctl.dsl import ast
from fctl.dsl.diagnostics import Reporter, suggest
from fctl.dsl.schema import DEFAULT_SPACING, DEFAULT_TEAM_SIZE, LAYOUT_SPECS, START_SPECS
from fctl.dsl.structure import all_of
from fctl.dsl.values import convert, integer, point, real
from fctl.geometry import wrap

Pose = tuple[float, float, float]

# Platoons: robots per platoon, and the bearing at which each platoon's head (its first robot)
# keeps the head of the platoon to its left, when the mission gives none.
DEFAULT_PLATOON = 10
DEFAULT_HEAD_BETA0 = math.radians(80.0)


def team_poses(
    mission: ast.Mission, world: Any, r: Reporter | None = None
) -> list[tuple[Pose, ast.Node]]:
    """Each robot's start pose with the node to blame for it; [] when a start name is unknown.

    Call on a checked mission: counts, parameters and the order of relative starts are valid.
    """
    placed = _layout_poses(mission, world, r)
    if not placed:
        return placed
    relative = _relative_layout(mission)
    starts = start_statements(mission)
    if relative is None and not starts:
        return placed
    targets = formation_targets(mission, len(placed))
    order = placement_order(len(placed), targets, starts, relative is not None)
    if isinstance(order, int):
        return []  # a cycle: check_starts reports it
    out = list(placed)
    for i in order:
        stmt = starts.get(i)
        if stmt is not None:
            frm = integer(stmt.source) - 1 if stmt.source is not None else targets[i]
            values = {p.name: real(convert(p.value, START_SPECS[p.name])) for p in stmt.params}
            out[i] = (relative_pose(out[frm][0], **values), stmt)
        elif relative is not None and targets[i] >= 0:
            out[i] = (relative_pose(out[targets[i]][0], **relative[0]), relative[1])
    return out


def relative_pose(of: Pose, d: float = DEFAULT_SPACING, beta: float = 0.0, gamma: float = 0.0) -> Pose:
    """The pose at which a robot measures (d, beta, gamma) of a robot at ``of``.

    The inverse of ``fctl.geometry.relative_state``: the robot's heading is the other's plus
    gamma, and the other robot lies d away along that heading turned by beta.
    """
    theta = float(wrap(of[2] + gamma))
    return (of[0] - d * math.cos(theta + beta), of[1] - d * math.sin(theta + beta), theta)


def start_statements(mission: ast.Mission) -> dict[int, ast.StartStmt]:
    """The first ``start`` statement of each robot (index from 0); the checker refuses repeats."""
    out: dict[int, ast.StartStmt] = {}
    for stmt in all_of(mission, ast.StartStmt):
        out.setdefault(integer(stmt.robot) - 1, stmt)
    return out


def formation_targets(mission: ast.Mission, n: int) -> list[int]:
    """Whom each robot follows (index, -1 for the leader): the chain, platoons, then ``follows``."""
    targets = [i - 1 for i in range(n)]
    platoons = platoon_tree(mission, n)
    if platoons is not None:
        targets = platoons[0]
    for follows in all_of(mission, ast.FollowsStmt):
        for link in follows.links:
            targets[integer(link.follower) - 1] = integer(link.target) - 1
    return targets


def placement_order(
    n: int, targets: list[int], starts: dict[int, ast.StartStmt], relative: bool
) -> list[int] | int:
    """Robots in an order that places each after the robot it is placed from.

    Returns the index of a robot on a cycle instead (``start 2 from 3`` with 3 placed from 2).
    """
    def source(i: int) -> int:
        stmt = starts.get(i)
        if stmt is not None:
            return integer(stmt.source) - 1 if stmt.source is not None else targets[i]
        return targets[i] if relative else -1

    order: list[int] = []
    state = [0] * n  # 0: not placed, 1: being placed, 2: placed
    for first in range(n):
        path, i = [], first
        while i >= 0 and state[i] == 0:
            state[i] = 1
            path.append(i)
            i = source(i)
        if i >= 0 and state[i] == 1:
            return i
        for j in reversed(path):
            state[j] = 2
            order.append(j)
    return order


def check_starts(mission: ast.Mission, r: Reporter, n: int | None) -> None:
    """Errors for ``start`` statements naming robots that do not exist, twice, or in a cycle."""
    from fctl.dsl.check import check_params, value_or_none

    seen: dict[int, ast.StartStmt] = {}
    valid = n is not None
    for stmt in all_of(mission, ast.StartStmt):
        if stmt.joiner is not None and stmt.joiner.text != "from":
            r.error(
                "syntax",
                f"unexpected word {stmt.joiner.text!r}",
                stmt.joiner,
                hint="write 'start N from M d=... beta=... gamma=...'",
            )
            valid = False
        check_params(r, stmt.params, START_SPECS, "start")
        if "d" not in {p.name for p in stmt.params}:
            r.error("team", "a start needs the distance d", stmt, hint="start N from M d=0.8 beta=0deg gamma=0deg")
        robot = value_or_none(r, integer, "a robot number", stmt.robot, "robot")
        frm = (
            value_or_none(r, integer, "a robot number", stmt.source, "robot")
            if stmt.source is not None
            else None
        )
        if robot is None or (stmt.source is not None and frm is None) or n is None:
            valid = False
            continue
        if robot > n or (frm is not None and frm > n):
            bad = robot if robot > n else frm
            r.error("team", f"robot {bad} does not exist: the team has {n} robots", stmt)
            valid = False
        elif frm == robot:
            r.error("team", f"robot {robot} cannot start relative to itself", stmt.source or stmt)
            valid = False
        elif robot == 1 and frm is None:
            r.error(
                "team",
                "robot 1 leads and has no target to start from",
                stmt,
                hint="name the robot it starts from: 'start 1 from M ...'",
            )
            valid = False
        elif robot in seen:
            r.error(
                "duplicate",
                f"robot {robot} is given two starts",
                stmt,
                hint=f"first at line {seen[robot].span.line}",
            )
            valid = False
        else:
            seen[robot] = stmt
    if not valid or n is None or not seen:
        return
    targets = formation_targets(mission, n)
    if any(not -1 <= t < n for t in targets):
        return  # a bad follows link, reported by the follows check
    cycle = placement_order(n, targets, start_statements(mission), _relative_layout(mission) is not None)
    if isinstance(cycle, int):
        stmt = start_statements(mission).get(cycle) or next(iter(seen.values()))
        r.error(
            "team",
            f"robot {cycle + 1} is placed relative to a robot placed relative to it",
            stmt,
            hint="relative starts must lead back to a robot placed in world coordinates",
        )


def _relative_layout(mission: ast.Mission) -> tuple[dict[str, float], ast.Node] | None:
    """The (d, beta, gamma) of a ``relative`` layout and its node, or None for other placements."""
    team = next((s for s in mission.statements if isinstance(s, ast.TeamStmt)), None)
    placement = team.placement if team is not None else None
    if not isinstance(placement, ast.Layout) or placement.shape != "relative":
        return None
    values = {
        p.name: real(convert(p.value, LAYOUT_SPECS[p.name]))
        for p in placement.params
        if p.name in ("d", "beta", "gamma")
    }
    return values, placement


def _layout_poses(
    mission: ast.Mission, world: Any, r: Reporter | None = None
) -> list[tuple[Pose, ast.Node]]:
    """Start poses of the team statement alone (a ``relative`` layout: every robot at origin)."""
    team = next((s for s in mission.statements if isinstance(s, ast.TeamStmt)), None)
    where: ast.Node = team if team is not None else mission
    placement = team.placement if team is not None else None
    count = integer(team.count, "team") if team is not None and team.count is not None else None
    if isinstance(placement, ast.PoseList):
        return [(point(p, with_heading=True), p) for p in placement.poses]  # type: ignore[misc]
    if isinstance(placement, ast.StartList):
        starts: dict[str, Pose] = dict(getattr(world, "starts", {}) or {})
        out: list[tuple[Pose, ast.Node]] = []
        for w in placement.names:
            if w.text not in starts:
                if r is not None:
                    hint = suggest(w.text, starts) or (
                        "the world's starts: " + ", ".join(sorted(starts))
                        if starts
                        else "the world names no starts"
                    )
                    r.error("placement", f"the world has no start called {w.text!r}", w, hint=hint)
                return []
            x, y, theta = starts[w.text]
            out.append(((float(x), float(y), float(theta)), w))
        return out
    shape = placement.shape if isinstance(placement, ast.Layout) else "line"
    params = (
        {p.name: convert(p.value, LAYOUT_SPECS[p.name]) for p in placement.params}
        if isinstance(placement, ast.Layout)
        else {}
    )
    n = count if count is not None else DEFAULT_TEAM_SIZE
    spacing = real(params.get("spacing", DEFAULT_SPACING))
    heading = real(params.get("heading", 0.0))
    origin = params.get("origin", (0.0, 0.0))
    ox, oy = origin if isinstance(origin, tuple) else (0.0, 0.0)
    columns = int(real(params.get("columns", math.ceil(math.sqrt(n)))))
    size = int(real(params.get("size", DEFAULT_PLATOON)))
    right = (math.sin(heading), -math.cos(heading))
    back = (-math.cos(heading), -math.sin(heading))
    poses = []
    side: float
    row: float
    for i in range(n):
        if shape == "line":
            side, row = i, 0
        elif shape == "relative":
            side, row = 0, 0  # placed from their targets by team_poses
        elif shape == "column":
            side, row = 0, i
        elif shape == "platoons":
            # Heads start where their serial set-point puts them: an echelon, each head
            # spacing / tan(head_beta0) behind the one on its left.
            head = real(params.get("head_beta0", DEFAULT_HEAD_BETA0))
            # A negative head_beta0 puts each platoon on the left of the one before.
            side = math.copysign(i // size, head)
            row = i % size + (i // size) / math.tan(abs(head))
        else:
            side, row = i % columns, i // columns
        x = ox + spacing * (side * right[0] + row * back[0])
        y = oy + spacing * (side * right[1] + row * back[1])
        poses.append(((x, y, heading), where))
    return poses


def check_placement(
    mission: ast.Mission,
    r: Reporter,
    world: Any,
    robot: Any,
    profiles: Mapping[str, Any] | None = None,
) -> None:
    """Errors for robots that start inside an obstacle or overlapping another robot.

    Each robot has its own footprint: the radius of its ``robots N: profile REF`` (loaded in
    ``profiles``, by REF), else the team's ``robot``."""
    placed = team_poses(mission, world, r)
    if not placed:
        return
    radii = robot_radii(mission, len(placed), robot, profiles or {})
    xy = np.array([[p[0], p[1]] for p, _ in placed], dtype=float)
    _check_bounds(r, world, xy, placed)
    reported = 0
    clearance = np.asarray(world.signed_distance(xy), dtype=float)
    for i in np.flatnonzero(clearance < radii):
        node = placed[i][1]
        where = (
            "inside an obstacle" if clearance[i] < 0 else f"{clearance[i]:.3g} m from an obstacle"
        )
        r.error(
            "placement",
            f"robot {i + 1} starts {where} at ({xy[i, 0]:g}, {xy[i, 1]:g}); its radius is {radii[i]:g} m",
            node,
            hint="move the team ('team ... origin=(x, y)') or change the start poses",
        )
        reported += 1
        if reported >= 5:
            return
    # Candidates within twice the largest radius, then each pair against its own two radii.
    for a, b in _close_pairs(xy, 2.0 * float(radii.max())):
        gap = float(np.hypot(*(xy[a] - xy[b])))
        need = float(radii[a] + radii[b])
        if gap >= need:
            continue
        r.error(
            "placement",
            f"robots {a + 1} and {b + 1} overlap at their start: {gap:.3g} m apart, they need {need:g} m",
            placed[b][1],
            hint="increase the spacing",
        )
        reported += 1
        if reported >= 5:
            return


def _check_bounds(r: Reporter, world: Any, xy: np.ndarray, placed: list[tuple[Pose, ast.Node]]) -> None:
    """A warning for robots whose centre starts outside the world's bounds: the run counts each
    as an ``out_of_bounds`` event at once (``fctl.engine.safety``), so the mission is not what
    its world describes. A centre on the boundary is inside, as there."""
    b = getattr(world, "bounds", None)
    if b is None or not len(xy):
        return
    x, y = xy[:, 0], xy[:, 1]
    out = np.flatnonzero((x < b.xmin) | (x > b.xmax) | (y < b.ymin) | (y > b.ymax))
    if not len(out):
        return
    first = int(out[0])
    listed = ", ".join(str(int(i) + 1) for i in out[:5]) + (", ..." if len(out) > 5 else "")
    lo, hi = xy[out].min(axis=0), xy[out].max(axis=0)
    r.warning(
        "placement",
        f"{len(out)} of {len(xy)} robots start outside the world's bounds "
        f"(x {b.xmin:g}..{b.xmax:g}, y {b.ymin:g}..{b.ymax:g}): robots {listed}, "
        f"from ({lo[0]:.3g}, {lo[1]:.3g}) to ({hi[0]:.3g}, {hi[1]:.3g}); each is an out_of_bounds event at t = 0",
        placed[first][1],
        hint="move the team ('team ... origin=(x, y)'), or use a world whose bounds hold it",
    )


def robot_radii(mission: ast.Mission, n: int, robot: Any, profiles: Mapping[str, Any]) -> np.ndarray:
    """Each robot's footprint radius: its own profile's where it has one (and it loaded)."""
    from fctl.dsl.per_robot import per_robot

    radii = np.full(n, float(robot.radius))
    if profiles:
        own = per_robot(mission, n, Reporter(mission)).profiles  # checked already: no reports
        for i, (ref, _) in own.items():
            if 0 <= i < n and ref in profiles:
                radii[i] = float(profiles[ref].radius)
    return radii


def _close_pairs(xy: np.ndarray, limit: float) -> list[tuple[int, int]]:
    """Index pairs (i < j) closer than ``limit``: a sweep along x, so large teams stay cheap."""
    order = np.argsort(xy[:, 0], kind="stable")
    xs = xy[order, 0]
    ends = np.searchsorted(xs, xs + limit, side="left")
    pairs = []
    for k in range(len(order)):
        if ends[k] <= k + 1:
            continue
        window = order[k + 1 : ends[k]]
        d = np.hypot(xy[window, 0] - xy[order[k], 0], xy[window, 1] - xy[order[k], 1])
        for j in window[d < limit]:
            a, b = int(order[k]), int(j)
            pairs.append((min(a, b), max(a, b)))
    return sorted(pairs)


def platoon_tree(
    mission: ast.Mission, n: int
) -> tuple[list[int], list[tuple[int, str, float]]] | None:
    """The formation graph and head set-points of a ``platoons`` team, or None for other layouts.

    Robots come in consecutive platoons of ``size``: each platoon is a serial column (every robot
    follows the one before it), and each platoon's head follows the head of the platoon on its
    left at bearing ``head_beta0`` and distance ``spacing / sin(head_beta0)``, so that the heads
    drive abreast, ``spacing`` apart: the paper's sub-leaders and cheap followers.
    """
    team = next((s for s in mission.statements if isinstance(s, ast.TeamStmt)), None)
    placement = team.placement if team is not None else None
    if not isinstance(placement, ast.Layout) or placement.shape != "platoons":
        return None
    params = {p.name: convert(p.value, LAYOUT_SPECS[p.name]) for p in placement.params}
    size = int(real(params.get("size", DEFAULT_PLATOON)))
    spacing = real(params.get("spacing", DEFAULT_SPACING))
    head = real(params.get("head_beta0", DEFAULT_HEAD_BETA0))
    targets = [-1] * n
    setpoints: list[tuple[int, str, float]] = []
    for i in range(1, n):
        if i % size:
            targets[i] = i - 1
        else:
            targets[i] = i - size
            setpoints.append((i, "serial.beta0", head))
            setpoints.append((i, "serial.d0", spacing / math.sin(abs(head))))
    return targets, setpoints
