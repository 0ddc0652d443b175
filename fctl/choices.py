"""Choices that more than one layer names, each defined once.

``DYNAMICS``: how a run moves its robots. ``physics`` steps PyBullet's multibody dynamics (wheel
motors, contacts); ``kinematic`` integrates the unicycle exactly and writes the poses. The
mission's ``dynamics`` key, the scenario, the command line's ``--dynamics`` and the backend all
read this tuple. The module imports nothing of fctl, so the command line's parser can.
"""

from __future__ import annotations

from typing import Literal, get_args

Dynamics = Literal["physics", "kinematic"]
DYNAMICS: tuple[Dynamics, ...] = get_args(Dynamics)
PHYSICS, KINEMATIC = DYNAMICS
