"""``fctl theory MISSION``: what the formation families' theory predicts for a mission's links
(``fctl.graph.theory``): each mode's rate in continuous time and under the control loop's hold,
and the bearing law's held scale change from the mission's start. Mission authors cite its
numbers in their ``expect`` clauses."""

from __future__ import annotations

import argparse

import numpy as np

from fctl.errors import ConfigError


def cmd_theory(a: argparse.Namespace) -> int:
    from fctl.dsl import compile_mission
    from fctl.graph.theory import FAMILY_LAWS, Start, TheoryError, mission_gains, report

    sc = compile_mission(a.mission, {}).scenario
    if sc.links is None:
        raise ConfigError("the mission has no links: nothing for the families' theory to predict", path=str(a.mission), hint="give the graph: links ring, shape at (x, y), ...")
    gains = mission_gains(sc.automaton) or dict.fromkeys(FAMILY_LAWS, 1.0)
    if a.k is not None:
        gains = dict.fromkeys(gains, a.k)
    dt = 1.0 / sc.timing.control_rate
    start = Start(np.array([pose[:2] for pose in sc.team.poses], dtype=float), int(round(sc.duration / dt)))
    try:
        text = report(sc.links, sc.team.size, gains, dt, start)
    except TheoryError as err:
        raise ConfigError(str(err), path=str(a.mission)) from None
    print(text)
    return 0
