"""Checks of a mission's laws against its robots' drives: a velocity law (``command="velocity"``)
on a robot whose drive has no rule for it (the car) is an error at the law's name, naming the
law, the robots and the drive (``fctl.registry.commands.refusals``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from fctl.dsl import ast
from fctl.dsl.check import Context
from fctl.dsl.diagnostics import Reporter
from fctl.dsl.per_robot import per_robot
from fctl.dsl.structure import modes_of, terms_of
from fctl.registry.commands import refusals
from fctl.registry.drives import get_drive
from fctl.registry.laws import all_laws
from fctl.registry.table import RegistryError


def check_commands(
    mission: ast.Mission, r: Reporter, ctx: Context, robot: Any, profiles: Mapping[str, Any] | None
) -> None:
    """One error per velocity law's first term and each drive of its robots that refuses it."""
    laws = all_laws()
    first: dict[str, ast.Term] = {}
    for mode in modes_of(mission):
        for term in terms_of(mode.body):
            law = laws.get(term.behaviour)
            if law is not None and law.output == "velocity":
                first.setdefault(law.name, term)
    if not first or ctx.team_size is None:
        return
    try:
        drives = [get_drive(p.drive) for p in _profiles(mission, ctx.team_size, robot, profiles or {})]
    except RegistryError:
        return  # the profile's own check reports an unknown drive
    leader_avoids = any(isinstance(s, ast.LeaderAvoids) for s in mission.statements)
    leaderless = any(isinstance(s, ast.LeaderNone) for s in mission.statements)
    for refusal in refusals([laws[name] for name in first], drives, leader_avoids, leaderless=leaderless):
        r.error("drive", refusal.message, first[refusal.law.name], hint=refusal.hint)


def _profiles(mission: ast.Mission, n: int, robot: Any, profiles: Mapping[str, Any]) -> list[Any]:
    """Each robot's profile: its own (``robots 3, 4: profile car``) where it loaded, else the team's."""
    own = per_robot(mission, n, Reporter(mission)).profiles  # checked already: no reports
    return [profiles.get(own[i][0], robot) if i in own else robot for i in range(n)]
