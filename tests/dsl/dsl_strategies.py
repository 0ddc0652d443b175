"""Hypothesis strategies for random mission syntax trees (canonical: what the parser builds).

Names avoid every keyword; values and statements cover each construct of mission.lark.
"""

from __future__ import annotations

from hypothesis import strategies as st

from fctl.dsl import ast
from fctl.dsl.parse import reserved_words
from fctl.dsl.units import UNITS

_RESERVED = reserved_words() | {"then", "nan", "inf", "infinity"}
names = st.from_regex(r"[a-z_][a-z0-9_]{0,7}", fullmatch=True).filter(lambda s: s not in _RESERVED)
magnitudes = st.one_of(
    st.integers(-1000, 1000).map(float),
    st.floats(min_value=-1e9, max_value=1e9, allow_nan=False, allow_infinity=False),
)
quantities = st.builds(ast.Quantity, magnitudes, st.sampled_from(["", *UNITS]))
words = st.builds(ast.Word, names)
texts = st.builds(
    ast.Text,
    st.text(st.characters(blacklist_characters='"\n\r', blacklist_categories=("Cs",)), max_size=12),
)
points = st.builds(ast.Point, st.lists(quantities, min_size=2, max_size=3).map(tuple))
values = st.one_of(
    quantities,
    words,
    texts,
    points,
    st.builds(ast.Interval, quantities, quantities),
    st.builds(ast.RampValue, quantities, quantities, quantities),
)
params = st.builds(ast.Param, names, values)
param_lists = st.lists(params, max_size=3).map(tuple)
maybe_q = st.none() | quantities
scopes = st.sampled_from(["self", "leader", "any"])

events = st.one_of(
    st.builds(ast.Event, st.just("obstacle"), scopes, maybe_q, st.none(), maybe_q),
    st.builds(ast.Event, st.just("clear"), scopes, maybe_q, maybe_q, maybe_q),
    st.builds(ast.Event, st.just("converged"), scopes, maybe_q, st.none(), maybe_q),
    st.builds(ast.Event, st.sampled_from(["time", "in_mode"]), scopes, quantities),
    st.builds(ast.Event, st.sampled_from(["lost", "found"]), scopes),
    st.builds(ast.Event, st.just("waypoint"), scopes, maybe_q),
)
guards = st.recursive(
    events,
    lambda inner: st.one_of(
        st.builds(ast.AllOf, st.lists(inner, min_size=2, max_size=3).map(tuple)),
        st.builds(ast.AnyOf, st.lists(inner, min_size=2, max_size=3).map(tuple)),
        st.builds(ast.NotG, inner),
    ),
    max_leaves=6,
)
terms = st.builds(
    ast.Term, st.sampled_from(["serial", "parallel", "parallel10", "avoid"]), param_lists
)
bodies = st.one_of(
    terms, st.builds(ast.Blend, param_lists, st.lists(terms, min_size=1, max_size=3).map(tuple))
)
exits = st.none() | st.builds(ast.Until, guards) | st.builds(ast.For, quantities)
phases = st.builds(ast.Phase, bodies, st.none() | names, maybe_q, st.booleans(), exits)
placements = st.one_of(
    st.none(),
    st.builds(ast.Layout, st.sampled_from(["line", "column", "grid"]), param_lists),
    st.builds(ast.PoseList, st.lists(points, min_size=1, max_size=3).map(tuple)),
    st.builds(ast.StartList, st.lists(words, min_size=1, max_size=3).map(tuple)),
)
teams = st.builds(ast.TeamStmt, maybe_q, placements).filter(
    lambda t: t.count is not None or t.placement is not None
)
sweep_values = st.one_of(
    st.builds(ast.SweepRange, quantities, quantities, maybe_q),
    st.builds(ast.SweepList, st.lists(quantities | words, min_size=1, max_size=3).map(tuple)),
)
dotted = st.lists(names, min_size=1, max_size=3).map(".".join)
sweep_items = st.one_of(
    st.builds(ast.SweepParam, dotted, sweep_values), st.builds(ast.SweepSeeds, sweep_values)
)
metrics = st.sampled_from(
    ["error", "lost", "collisions", "switches", "zeno", "min_distance", "min_obstacle_distance"]
)
ops = st.sampled_from(["<", "<=", ">", ">=", "=="])
refs = names | st.text(
    st.characters(blacklist_characters='"\n\r', blacklist_categories=("Cs",)), max_size=12
)

statements = st.one_of(
    st.builds(ast.MissionName, refs),
    st.builds(ast.WorldRef, refs),
    st.builds(ast.RobotRef, refs),
    teams,
    st.builds(
        ast.FollowsStmt,
        st.lists(st.builds(ast.Link, quantities, quantities), min_size=1, max_size=3).map(tuple),
    ),
    st.builds(
        ast.LinksStmt,
        st.lists(st.builds(ast.GraphLink, quantities, quantities, param_lists), min_size=1, max_size=3).map(tuple),
    ),
    st.builds(ast.LinksStmt, graph=st.builds(ast.Word, st.sampled_from(["ring", "complete"])), params=param_lists),
    st.builds(ast.LinksStmt, graph=st.just(ast.Word("within")), radius=quantities, params=param_lists),
    st.builds(ast.ShapeStmt, st.lists(points, min_size=1, max_size=3).map(tuple)),
    st.builds(ast.LeaderNone),
    st.builds(ast.LeaderSet, st.lists(params, min_size=1, max_size=3).map(tuple)),
    st.builds(ast.LeaderAt, quantities, st.lists(params, min_size=1, max_size=3).map(tuple)),
    st.builds(
        ast.LeaderWaypoints, st.lists(points, min_size=1, max_size=3).map(tuple), param_lists
    ),
    st.builds(ast.LeaderAvoids),
    st.builds(
        ast.SectionStmt,
        st.sampled_from(["neighbour", "obstacle", "limits", "rates", "switching"]),
        st.lists(params, min_size=1, max_size=3).map(tuple),
    ),
    st.builds(ast.SensorStmt, words, words, param_lists),
    words.flatmap(lambda kind: st.builds(ast.SensorStmt, st.just(kind), st.just(kind), param_lists)),
    st.builds(ast.Setting, st.sampled_from(["duration", "seed", "hop_delay"]), quantities),
    st.builds(
        ast.Setting,
        st.just("dynamics"),
        st.builds(ast.Word, st.sampled_from(["physics", "kinematic"])),
    ),
    st.builds(ast.Chain, st.lists(phases, min_size=1, max_size=3).map(tuple)),
    st.builds(ast.ModeStmt, names, bodies, maybe_q, st.booleans()),
    st.builds(ast.EdgeStmt, words, words, guards, maybe_q),
    st.builds(ast.ExpectNoCollision),
    st.builds(ast.ExpectComplete),
    st.builds(ast.ExpectCompare, metrics, ops, quantities, maybe_q, maybe_q),
    st.builds(ast.ExpectMode, names, quantities, maybe_q),
    st.builds(ast.SweepStmt, st.lists(sweep_items, min_size=1, max_size=3).map(tuple)),
)
missions = st.builds(ast.Mission, st.lists(statements, max_size=6).map(tuple))
