"""A run's results, read one way: ``RunData`` over a run directory, and the measures of a run.

``fctl.engine.results.Results`` holds a finished run in memory; ``fctl.results`` reads what a
run wrote to disk (``rundir``: the arrays, events, summary and scene, with the hardening a
folder from anywhere needs) and measures it (``measures``: position error, distances between
robots, obstacle clearance). Expectations, plots, renders, exports, batches, windowed metrics
and the reproduction report read runs only through here. No matplotlib and no PyBullet.
"""

from fctl.results.files import (
    FLOAT_COLUMNS,
    bounds_warnings,
    read_events,
    read_json,
    read_trajectory,
)
from fctl.results.measures import (
    closest_obstacle,
    closest_pair,
    min_robot_distance,
    obstacle_clearance,
    pair_distances,
    position_error,
)
from fctl.results.rundir import RunData, load_run, open_run
from fctl.results.scene import WorldGeometry, run_limits, world_geometry

__all__ = [
    "FLOAT_COLUMNS",
    "RunData",
    "WorldGeometry",
    "bounds_warnings",
    "closest_obstacle",
    "closest_pair",
    "load_run",
    "min_robot_distance",
    "obstacle_clearance",
    "open_run",
    "pair_distances",
    "position_error",
    "read_events",
    "read_json",
    "read_trajectory",
    "run_limits",
    "world_geometry",
]
