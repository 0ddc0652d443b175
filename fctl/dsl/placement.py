"""Where the team starts: poses from a layout, a list or the world's named starts, and the check
that no robot starts inside an obstacle or another robot.

Layouts, with heading h and spacing s from ``origin`` (robot 1, the leader):
``line``: side by side, each next robot s to the right of the previous one (the paper's start
on the y-axis for a team heading along x; beta0 = +90deg puts each follower on its target's
right); ``column``: one behind the other; ``grid``: rows of ``columns`` robots side by side,
each row s behind the previous.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fctl.dsl import ast
from fctl.dsl.diagnostics import Reporter, suggest
from fctl.dsl.schema import DEFAULT_SPACING, DEFAULT_TEAM_SIZE, LAYOUT_SPECS
from fctl.dsl.values import convert, integer, point, real

Pose = tuple[float, float, float]

# Platoons: robots per platoon, and the bearing at which each platoon's head (its first robot)
# keeps the head of the platoon to its left, when the mission gives none.
DEFAULT_PLATOON = 10
DEFAULT_HEAD_BETA0 = math.radians(80.0)


def team_poses(
    mission: ast.Mission, world: Any, r: Reporter | None = None
) -> list[tuple[Pose, ast.Node]]:
    """Each robot's start pose with the node to blame for it; [] when a start name is unknown.

    Call on a checked mission: counts and parameters are valid.
    """
    team = next((s for s in mission.statements if isinstance(s, ast.TeamStmt)), None)
    where: ast.Node = team if team is not None else mission
    placement = team.placement if team is not None else None
    count = integer(team.count, "count") if team is not None and team.count is not None else None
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


def check_placement(mission: ast.Mission, r: Reporter, world: Any, robot: Any) -> None:
    """Errors for robots that start inside an obstacle or overlapping another robot."""
    placed = team_poses(mission, world, r)
    if not placed:
        return
    radius = float(robot.radius)
    xy = np.array([[p[0], p[1]] for p, _ in placed], dtype=float)
    reported = 0
    clearance = np.asarray(world.signed_distance(xy), dtype=float)
    for i in np.flatnonzero(clearance < radius):
        node = placed[i][1]
        where = (
            "inside an obstacle" if clearance[i] < 0 else f"{clearance[i]:.3g} m from an obstacle"
        )
        r.error(
            "placement",
            f"robot {i + 1} starts {where} at ({xy[i, 0]:g}, {xy[i, 1]:g}); its radius is {radius:g} m",
            node,
            hint="move the team ('team ... origin=(x, y)') or change the start poses",
        )
        reported += 1
        if reported >= 5:
            return
    for a, b in _close_pairs(xy, 2.0 * radius):
        gap = float(np.hypot(*(xy[a] - xy[b])))
        r.error(
            "placement",
            f"robots {a + 1} and {b + 1} overlap at their start: {gap:.3g} m apart, they need {2 * radius:g} m",
            placed[b][1],
            hint="increase the spacing",
        )
        reported += 1
        if reported >= 5:
            return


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
