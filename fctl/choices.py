"""Choices that more than one layer names, each defined once.

``DYNAMICS``: how a run moves its robots. ``physics`` steps PyBullet's multibody dynamics (wheel
motors, contacts); ``kinematic`` integrates the unicycle exactly and writes the poses. The
mission's ``dynamics`` key, the scenario, the command line's ``--dynamics`` and the backend all
read this tuple. ``SIMULATORS``: what simulates the world: ``pybullet`` (the default, either
dynamics) or ``native`` (``fctl.world2d``, kinematic runs only); the mission's ``simulator``
statement, the scenario, ``--simulator`` and ``fctl.engine.backend.BACKENDS`` read it.
``TRAJECTORY_FORMATS``: the file a run logs its rows to: ``csv`` (trajectory.csv, the default) or
``parquet`` (trajectory.parquet, streamed; the ``export`` extra's pyarrow); the mission's
``trajectory`` statement, the scenario and ``--trajectory`` read it. The module imports nothing
of fctl, so the command line's parser can.
"""

from __future__ import annotations

from typing import Literal, get_args

Dynamics = Literal["physics", "kinematic"]
DYNAMICS: tuple[Dynamics, ...] = get_args(Dynamics)
PHYSICS, KINEMATIC = DYNAMICS

Simulator = Literal["pybullet", "native"]
SIMULATORS: tuple[Simulator, ...] = get_args(Simulator)
PYBULLET, NATIVE = SIMULATORS

TrajectoryFormat = Literal["csv", "parquet"]
TRAJECTORY_FORMATS: tuple[TrajectoryFormat, ...] = get_args(TrajectoryFormat)
CSV, PARQUET = TRAJECTORY_FORMATS
