"""User code for the tests of laws and events loaded by a mission's ``use``: files written to a
temporary folder (never inside fctl/), and the closed forms they are checked against."""

from __future__ import annotations

import csv
from pathlib import Path

# A constant (v, omega) law: in kinematic dynamics each robot drives an exact circle of radius
# v / omega about the point v / omega to the left of its start.
CIRCLE_LAW = '''\
import numpy as np

from fctl.registry import Param, register_law


@register_law(
    "circle",
    slot="serial",
    params={
        "v": Param(0.2, "speed", "any", "forward speed"),
        "omega": Param(0.5, "angular_speed", "nonnegative", "turn rate"),
    },
    doc="drive a circle at constant (v, omega), whatever the sensors say",
)
def circle(x, p):
    return np.broadcast_to(p["v"], x.d.shape), np.broadcast_to(p["omega"], x.d.shape)
'''

# A user event: the target's bearing leaves a cone, |beta| > X.
BEARING_EVENT = '''\
import numpy as np

from fctl.registry import Arg, register_event


def _logged(ctx, i):
    return {"beta": float(ctx.obs.beta[i])}


@register_event(
    "bearing",
    syntax="bearing beyond {value}",
    value=Arg("angle", "positive", label="bearing beyond"),
    describe="bearing beyond {value:g}",
    logged=_logged,
    doc="the target's bearing leaves the cone |beta| <= X",
)
def bearing(ctx):
    return np.abs(ctx.obs.beta) > ctx.event.value
'''

# Two robots side by side on the ideal (unlimited) robot, exact kinematics, perfect sensing:
# robot 2 starts at (0, -1) heading 0, so its circle has its centre at (0, -1 + v / omega).
CIRCLE_MISSION = '''\
use "laws/circle.py"

robot ideal
team 2 line spacing=1
dynamics kinematic
duration 6s
leader v=0 omega=0
neighbour range=100 fov=360deg noise_d=0 noise_beta=0 noise_gamma=0

circle v=0.2 omega=0.5
'''


def write_user_files(folder: Path, mission: str = CIRCLE_MISSION, name: str = "c") -> Path:
    """The circle law under folder/laws/, and the mission folder/<name>.mission using it."""
    (folder / "laws").mkdir(parents=True, exist_ok=True)
    (folder / "laws" / "circle.py").write_text(CIRCLE_LAW)
    path = folder / f"{name}.mission"
    path.write_text(mission)
    return path


def follower_rows(trajectory: Path, robot: int = 2) -> list[dict[str, str]]:
    with trajectory.open(newline="") as fh:
        return [r for r in csv.DictReader(fh) if int(r["robot"]) == robot]


def circle_residual(trajectory: Path, v: float, omega: float, start: tuple[float, float]) -> float:
    """The largest | |p - c| - v / omega | over the follower's logged poses (heading 0 at start)."""
    radius = v / omega
    cx, cy = start[0], start[1] + radius
    rows = follower_rows(trajectory)
    assert len(rows) > 10
    return max(abs(((float(r["x"]) - cx) ** 2 + (float(r["y"]) - cy) ** 2) ** 0.5 - radius) for r in rows)
