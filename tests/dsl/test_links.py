"""``links``, ``shape`` and ``leader none``: the interaction graph in the mission language.

Syntax and the tree, compilation to ``Scenario.links`` (named graphs resolved, 0-based) and
``Scenario.leaderless``, the summary record, ``fmt``, and every check of ``fctl check`` with its
location, on laws of a file the missions use (LAWS), declared the way the formation families
declare theirs.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from fctl.cli import main
from fctl.dsl import ast, compile_text, format_mission, parse_mission
from fctl.errors import FctlError
from fctl.scenario.links import Link, Links

pytestmark = pytest.mark.usefixtures("forget_user_code")

LAW = "drive v=0.1\n"  # a law that tracks no target: a leaderless team may run it


# The laws of the checks, declared as the formation families declare theirs: rigid_d a
# distance-based law (body-frame relpos), rigid_b a bearing law (world-frame relpos), shift a
# displacement law reading no sensor. They command nothing: only ``fctl check`` meets them.
LAWS = """\
import numpy as np

from fctl.registry import register_law


def still(x, p):
    return np.zeros_like(x.d), np.zeros_like(x.d)


register_law("rigid_d", links=("d",), reads=("relpos", {"frame": "body"}), command="velocity", needs=())(still)
register_law("rigid_b", links=("bearing",), reads=("relpos", {"frame": "world"}), command="velocity", frame="world", needs=())(still)
register_law("shift", links=("dx", "dy"), command="velocity", frame="world", needs=())(still)
"""


def _links(text: str) -> Links | None:
    return compile_text(text + LAW, "t.mission").scenario.links


def _check(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, laws: bool = False) -> tuple[int, list[str]]:
    """``fctl check``'s exit status and its diagnostics' first lines, the path as its name;
    ``laws``: the mission uses LAWS (a last line, so the others keep their numbers)."""
    path = tmp_path / "t.mission"
    if laws:
        (tmp_path / "laws.py").write_text(LAWS, encoding="utf-8")
        text += 'use "laws.py"\n'
    path.write_text(text, encoding="utf-8")
    code = main(["check", str(path)])
    captured = capsys.readouterr()
    lines = [line.replace(str(path), path.name) for line in (captured.out + captured.err).splitlines()]
    return code, [line for line in lines if ": error: " in line or ": warning: " in line]


# ---- syntax -----------------------------------------------------------------------------------


def test_a_list_of_links_keeps_each_links_own_parameters() -> None:
    (stmt,) = parse_mission("links 1-2 d=1.2, 2-3 dx=1 dy=0, 3 - 1\n", "t").statements
    assert isinstance(stmt, ast.LinksStmt) and stmt.graph is None and stmt.params == ()
    first, second, third = stmt.links
    assert (first.a, first.b) == (ast.Quantity(1), ast.Quantity(2))
    assert [p.name for p in first.params] == ["d"] and first.params[0].value == ast.Quantity(1.2)
    assert [p.name for p in second.params] == ["dx", "dy"]
    assert third.params == () and (third.span.line, third.span.column) == (1, 33)


def test_a_named_graphs_parameters_are_the_statements() -> None:
    ring, within = parse_mission("links ring d=1\nlinks within 2m bearing=30deg\n", "t").statements
    assert isinstance(ring, ast.LinksStmt) and isinstance(within, ast.LinksStmt)
    assert ring.graph == ast.Word("ring") and ring.links == () and [p.name for p in ring.params] == ["d"]
    assert within.graph == ast.Word("within") and within.radius == ast.Quantity(2, "m")
    assert (within.graph.span.line, within.graph.span.column) == (2, 7)


def test_shape_and_leader_none_parse_to_their_nodes() -> None:
    shape, none = parse_mission("shape at (0, 0), (1m, 0.5)\nleader none\n", "t").statements
    assert shape == ast.ShapeStmt((ast.Point((ast.Quantity(0), ast.Quantity(0))), ast.Point((ast.Quantity(1, "m"), ast.Quantity(0.5)))))
    assert none == ast.LeaderNone()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("links rnig\n", "t:1:7: error: unknown graph 'rnig': links are listed (1-2, 2-3) or named (ring, complete, within R)"),
        ("leader nnoe\n", "t:1:8: error: unexpected word 'nnoe' after 'leader'"),
        ("links 1-2,\n", "t:1:11: error: links lists undirected links 'A-B' or names a graph"),
        ("shape (0, 0)\n", "t:1:7: error: shape lists the desired position of each robot"),
    ],
    ids=["graph", "leader-word", "links-end", "shape-at"],
)
def test_syntax_errors_are_located(text: str, message: str) -> None:
    with pytest.raises(FctlError) as info:
        parse_mission(text, "t")
    assert str(info.value).startswith(message)


def test_a_word_that_only_opens_a_statement_may_be_a_value() -> None:
    # relpos frame=world: "world" is the keyword of the world statement, and a choice here.
    scenario = compile_text("sensor relpos frame=world\n" + LAW, "t.mission").scenario
    assert scenario.sensors[0].settings == {"frame": "world"}
    with pytest.raises(FctlError, match="a parameter needs a value after '='"):
        parse_mission("serial d0=until\n", "t")


@pytest.mark.parametrize(
    "text",
    [
        "links 1-2 d=1.2, 2-3 dx=1m dy=-0.5, 3-1 bearing=30deg\n",
        "links ring d=1\n",
        "links complete\n",
        "links within 2m bearing=0.5\n",
        "shape at (0, 0), (1, 0), (0.5, 0.8)\n",
        "team 3 line\nlinks ring\nshape at (0, 0), (1, 0), (0.5, 0.8)\n\nleader none\n",
    ],
    ids=["list", "ring", "complete", "within", "shape", "together"],
)
def test_fmt_round_trips(text: str) -> None:
    tree = parse_mission(text, "t")
    assert format_mission(tree) == text
    assert parse_mission(format_mission(tree), "t") == tree


def test_fctl_fmt_writes_the_canonical_text(tmp_path: Path) -> None:
    path = tmp_path / "t.mission"
    path.write_text("links   1 - 2  d=1.2 ,2-3\nshape at (0,0),(1,0),(2,1)\n", encoding="utf-8")
    assert main(["fmt", str(path)]) == 0
    assert path.read_text(encoding="utf-8") == "links 1-2 d=1.2, 2-3\nshape at (0, 0), (1, 0), (2, 1)\n"


# ---- compilation --------------------------------------------------------------------------------


def test_listed_links_compile_0_based_with_their_values_in_si() -> None:
    links = _links("team 3 line\nlinks 1-2 d=120cm, 2-3 dx=1 dy=0, 3-1 d=1 bearing=90deg\n")
    assert links == Links((Link(0, 1, d=1.2), Link(1, 2, dx=1.0, dy=0.0), Link(2, 0, d=1.0, bearing=math.pi / 2)))


def test_named_graphs_resolve_to_explicit_links() -> None:
    ring = _links("team 4 line\nlinks ring d=1\n")
    assert ring is not None and ring.pairs() == [(0, 1), (1, 2), (2, 3), (3, 0)]
    assert all(k.d == 1.0 for k in ring.links)
    complete = _links("team 4 line\nlinks complete\n")
    assert complete is not None and complete.pairs() == [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]


def test_within_links_the_pairs_whose_start_positions_are_close_enough() -> None:
    # A line of spacing 0.8: neighbours are 0.8 apart, the next but one 1.6.
    assert _links("team 4 line spacing=0.8\nlinks within 0.8m\n").pairs() == [(0, 1), (1, 2), (2, 3)]  # type: ignore[union-attr]
    assert _links("team 4 line spacing=0.8\nlinks within 1.7m\n").pairs() == [(0, 1), (0, 2), (1, 2), (1, 3), (2, 3)]  # type: ignore[union-attr]


def test_the_shape_gives_each_links_values() -> None:
    links = _links("team 3 line\nlinks 1-2, 2-3, 3-1\nshape at (0, 0), (1, 0), (1, 1)\n")
    assert links is not None and links.shape == ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0))
    first = links.resolved()[0]
    assert (first.dx, first.dy, first.d, first.bearing) == (1.0, 0.0, 1.0, 0.0)


def test_leader_none_makes_a_leaderless_team() -> None:
    assert compile_text("leader none\n" + LAW, "t.mission").scenario.leaderless is True
    assert compile_text(LAW, "t.mission").scenario.leaderless is False


def test_the_summary_records_links_and_leaderless_only_when_written() -> None:
    plain = compile_text("team 3 line\n" + LAW, "t.mission").parameters
    assert "links" not in plain and "leaderless" not in plain
    params = compile_text("team 3 line\nlinks 1-2 d=1, 2-3\nleader none\n" + LAW, "t.mission").parameters
    assert params["leaderless"] is True
    assert params["links"] == {
        "pairs": [[1, 2], [2, 3]], "dx": [None, None], "dy": [None, None], "d": [1.0, None],
        "bearing": [None, None], "shape": None,
    }  # fmt: skip


# ---- what is written --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("team 3 line\nlinks 1-4\n", ["t.mission:2:7: error: robot 4 does not exist: the team has 3 robots"]),
        ("team 3 line\nlinks 1-2, 2-2\n", ["t.mission:2:12: error: robot 2 cannot be linked with itself"]),
        ("team 3 line\nlinks 1-2, 3-1, 2-1\n", ["t.mission:2:17: error: robots 2 and 1 are linked twice (first at line 2, column 7)"]),
        ("team 3 line\nlinks 1-2 dx=1\n", ["t.mission:2:11: error: link 1-2 gives dx without dy: a displacement is dx and dy together (write dx=... dy=..., or d=... bearing=...)"]),
        ("team 3 line\nlinks ring dx=1 dy=1 d=2\n", ["t.mission:2:22: error: links ring gives both its displacement (dx, dy) and its d, which follows from it (write dx=... dy=... or d=... bearing=...)"]),
        ("team 3 line\nlinks 1-2 d=-1\n", ["t.mission:2:13: error: link 1-2 d must be positive, got -1"]),
        ("team 3 line\nlinks 1-2 d=2s\n", ["t.mission:2:13: error: link 1-2 d is a length (m, cm, mm), not a time (a bare number is in metres)"]),
        ("team 2 line\nlinks ring\n", ["t.mission:2:7: error: a ring links at least 3 robots; the team has 2 (link two robots with 'links 1-2')"]),
        ("team 3 line\nlinks ring\nshape at (0, 0), (1, 0)\n", ["t.mission:3:1: error: shape has 2 points for 3 robots (give one point per robot)"]),
        ("team 2 line\nlinks 1-2\nshape at (0, 0), (1, 0, 0)\n", ["t.mission:3:18: error: a shape point is a point (x, y) without a heading"]),
        ("team 2 line\nshape at (0, 0), (1, 0)\n", ["t.mission:2:1: error: shape gives the desired positions of the linked robots, and the mission has no 'links' (write e.g. 'links ring' or 'links 1-2, 2-3, 3-1', and 'shape at ...' for the desired positions)"]),
        ("team 2 line\nlinks 1-2\nlinks 2-1\n", ["t.mission:3:1: error: 'links' is given twice (first at line 2)"]),
        ("leader none\nleader v=0.1\n", ["t.mission:2:1: error: a leaderless team ('leader none') has no leader settings, schedule, waypoints or avoidance ('leader none' is at line 1; keep one or the other)"]),
        ("leader avoids\nleader none\n", ["t.mission:1:1: error: a leaderless team ('leader none') has no leader settings, schedule, waypoints or avoidance ('leader none' is at line 2; keep one or the other)"]),
    ],
    ids=["range", "self", "twice", "dx-alone", "both-kinds", "d-negative", "d-unit", "short-ring", "shape-count", "shape-heading", "shape-alone", "two-statements", "leader-set", "leader-avoids"],
)
def test_what_is_written_is_checked_with_its_location(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, expected: list[str]) -> None:
    assert _check(tmp_path, capsys, text + LAW) == (2, expected)


# ---- what the laws need -----------------------------------------------------------------------

RIGID = "robot omni\nteam 3 line\nlinks complete\nshape at (0, 0), (1, 0), (0.5, 0.8)\nleader none\n"


@pytest.mark.parametrize(
    "text",
    [
        RIGID + "sensor relpos\nrigid_d\n",
        RIGID + "sensor relpos frame=world\nrigid_b\n",
        RIGID + "shift\n",
        "robot omni\nteam 4 line\nlinks 1-2, 2-3, 3-4, 4-1, 1-3\nshape at (0, 0), (1, 0), (1, 1), (0, 1)\nsensor mocap = relpos\nrigid_d\n",
        "robot omni\nteam 3 line\nlinks complete d=1\nsensor relpos\nrigid_d\n",
    ],
    ids=["distance-triangle", "bearing-triangle", "displacement", "braced-square", "generic-triangle"],
)
def test_a_good_mission_checks_clean(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str) -> None:
    assert _check(tmp_path, capsys, text, laws=True) == (0, [])


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            "robot omni\nteam 3 line\nsensor relpos\nrigid_d\n",
            ["t.mission:4:1: error: the rigid_d law acts over the interaction graph, and the mission has no 'links' (write e.g. 'links ring' or 'links 1-2, 2-3, 3-1', and 'shape at ...' for the desired positions)"],
        ),
        (
            "robot omni\nteam 3 line\nlinks complete d=1\nrigid_d\n",
            ["t.mission:4:1: error: the rigid_d law reads a relpos sensor, and the mission fits none (fit one: 'sensor relpos frame=body')"],
        ),
        (
            "robot omni\nteam 3 line\nlinks complete d=1\nsensor relpos\nsensor cam = relpos\nrigid_d\n",
            ["t.mission:6:1: error: the rigid_d law reads the one relpos sensor, and the mission fits 2: relpos, cam (keep one relpos sensor)"],
        ),
        (
            "robot omni\nteam 3 line\nlinks complete d=1\nsensor relpos frame=world\nrigid_d\n",
            ["t.mission:4:15: error: sensor relpos frame=world: the rigid_d law reads relpos with frame=body (write frame=body)"],
        ),
        (
            RIGID + "sensor mocap = relpos\nrigid_b\n",
            ["t.mission:6:1: error: sensor mocap has frame=body (its default); the rigid_b law reads relpos with frame=world (write frame=world in 'sensor mocap ...')"],
        ),
        (
            RIGID + "sensor relpos frame=world\nrobot 2: relpos frame=body\nrigid_b\n",
            ["t.mission:7:17: error: sensor relpos frame=body on some robots: the rigid_b law reads relpos with frame=world on every robot (write frame=world or leave it to the team's)"],
        ),
        (
            "robot omni\nteam 3 line\nleader none\nserial d0=0.8\n",
            ["t.mission:4:1: error: the serial law tracks a target, and in a leaderless team ('leader none', line 3) robot 1 has none (a leaderless team runs laws over its links (consensus, distance, bearing); or give the team a leader)"],
        ),
    ],
    ids=["no-links", "no-sensor", "two-sensors", "wrong-setting", "wrong-default", "wrong-per-robot", "leaderless-tracking"],
)
def test_what_the_laws_need_is_checked_with_its_location(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, expected: list[str]) -> None:
    assert _check(tmp_path, capsys, text, laws=True) == (2, expected)


# ---- what the graph is --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            "robot omni\nteam 3 line\nlinks 1-2, 2-3 d=1\nsensor relpos\nrigid_d\n",
            ["t.mission:3:7: error: link 1-2 has no d: the rigid_d law reads each link's d (give the desired positions ('shape at ...') or the link's own values)"],
        ),
        (
            "robot omni\nteam 3 line\nlinks complete\nshape at (0, 0), (0, 0), (1, 1)\nsensor relpos\nrigid_d\n",
            ["t.mission:3:1: error: link 1-2 asks for distance 0: the rigid_d law needs robots 1 and 2 apart (give them different points in 'shape at ...')"],
        ),
        (
            "robot omni\nteam 4 line\nlinks 1-2, 3-4\nshape at (0, 0), (1, 0), (1, 1), (0, 1)\nshift\n",
            ["t.mission:3:1: error: the interaction graph is disconnected: its components are {1, 2}, {3, 4}; the shift law needs a connected graph (link the components)"],
        ),
        (
            "robot omni\nteam 4 line spacing=1\nlinks within 1m\nshape at (0, 0), (1, 0), (1, 1), (0, 1)\nshift\n",
            [],  # the line's neighbours are 1 m apart: a path, connected
        ),
        (
            "robot omni\nteam 4 line spacing=1\nlinks within 0.5m\nshape at (0, 0), (1, 0), (1, 1), (0, 1)\nshift\n",
            ["t.mission:3:1: error: the interaction graph is disconnected: its components are {1}, {2}, {3}, {4}; the shift law needs a connected graph (link the components)"],
        ),
        (
            "robot omni\nteam 4 line\nlinks ring\nshape at (0, 0), (1, 0), (1, 1), (0, 1)\nsensor relpos\nrigid_d\n",
            ["t.mission:3:1: error: the rigid_d law's target formation is not infinitesimally rigid (at the shape's positions): its rigidity matrix has rank 4, and 4 robots need 2N - 3 = 5 (1 short); the formation can deform keeping every linked distance (add a link such as 1-3)"],
        ),
        (
            "robot omni\nteam 4 line\nlinks ring d=1\nsensor relpos\nrigid_d\n",
            ["t.mission:3:1: error: the rigid_d law's target formation is not infinitesimally rigid (checked generically (no shape): at generic positions, seed 19): its rigidity matrix has rank 4, and 4 robots need 2N - 3 = 5 (1 short); the formation can deform keeping every linked distance (add a link such as 1-3)"],
        ),
        (
            "robot omni\nteam 3 line\nlinks complete\nshape at (0, 0), (1, 0), (2, 0)\nsensor relpos frame=world\nrigid_b\n",
            ["t.mission:3:1: error: the rigid_b law's target formation is not infinitesimally bearing rigid (at the shape's positions): its bearing rigidity matrix has rank 2, and 3 robots need 2N - 3 = 3 (1 short); the formation can deform keeping every linked bearing (no further link raises the rank at these positions (robots on one line?): move them apart)"],
        ),
        (
            "robot omni\nteam 4 line\nlinks ring\nshape at (0, 0), (1, 0), (1, 1), (0, 1)\nsensor relpos frame=world\nrigid_b\n",
            ["t.mission:3:1: error: the rigid_b law's target formation is not infinitesimally bearing rigid (at the shape's positions): its bearing rigidity matrix has rank 4, and 4 robots need 2N - 3 = 5 (1 short); the formation can deform keeping every linked bearing (add a link such as 1-3)"],
        ),
    ],
    ids=["unknown-d", "zero-d", "disconnected", "within-connected", "within-disconnected", "square", "generic-ring", "collinear-bearings", "bearing-square"],
)
def test_what_the_graph_is_is_checked_with_its_location(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, expected: list[str]) -> None:
    assert _check(tmp_path, capsys, text, laws=True) == (2 if expected else 0, expected)


def test_a_displacement_law_is_not_held_to_rigidity(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # A ring of 4 is not rigid, and consensus on displacements needs only a connected graph.
    text = "robot omni\nteam 4 line\nlinks ring\nshape at (0, 0), (1, 0), (1, 1), (0, 1)\nshift\n"
    assert _check(tmp_path, capsys, text, laws=True) == (0, [])


@pytest.mark.parametrize("law", ["consensus k=0.5", "bearing k=0.5"])
def test_a_family_law_on_a_car_is_refused_at_the_law(tmp_path: Path, capsys: pytest.CaptureFixture[str], law: str) -> None:
    # The families command a velocity (vx, vy); a car has no rule to realise one.
    sensor = "sensor relpos frame=world" if law.startswith("consensus") else "sensor cam = bearing frame=world fov=360deg"
    text = f"robot car\nteam 3 line\nlinks complete\nshape at (0, 0), (1, 0), (0.5, 0.8)\nleader none\n{sensor}\n{law}\n"
    rc, errors = _check(tmp_path, capsys, text)
    assert rc == 2
    assert [e.split(": error: ")[0] for e in errors] == ["t.mission:7:1"]
    assert "outputs a velocity (vx, vy), which robots 1, 2, 3 cannot follow: drive 'ackermann'" in errors[0]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            "robot omni\nteam 2001 grid\nleader none\nlinks ring\nsensor relpos frame=world\nconsensus\n",
            "t.mission:4:1: error: a team with links has at most 2000 robots (the laws' tables are N x N); this one has 2001",
        ),
        (
            "robot omni\nteam 1001 grid\nleader none\nlinks complete d=1\nsensor relpos frame=body\ndistance\n",
            "t.mission:4:7: error: links complete on 1001 robots is 500500 links, more than 500000",
        ),
    ],
    ids=["team", "complete"],
)
def test_a_graph_too_large_to_allocate_is_refused_at_the_links(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, expected: str) -> None:
    # Untrusted input: the dense tables and the link list are bounded before anything is built.
    rc, errors = _check(tmp_path, capsys, text)
    assert rc == 2 and len(errors) == 1 and errors[0].startswith(expected), errors


def test_rigidity_of_a_large_team_is_not_checked_and_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = "world empty\nrobot omni\nteam 201 grid\nleader none\nlinks ring d=1\nsensor relpos frame=body\ndistance\n"
    rc, lines = _check(tmp_path, capsys, text)
    assert rc == 0
    assert [line for line in lines if ": error: " in line] == []
    assert any(line.startswith("t.mission:5:1: warning: rigidity not checked: 201 robots, more than 200") for line in lines), lines
