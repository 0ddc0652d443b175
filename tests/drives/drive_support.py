"""One robot driven open loop by a constant reference, for the drives' closed-form tests."""

from __future__ import annotations

from typing import Any

import numpy as np

import fctl
from fctl.automaton.model import Mode, Term, single_mode
from fctl.registry.drives import DriveCommand
from fctl.scenario import ConstantReference, Scenario, Team, named_profile, named_world

# Limits so large that nothing saturates after the first tick: the closed forms hold from t = 0.
UNLIMITED = {"v_max": 1e3, "omega_max": 1e3, "accel_max": 1e9, "alpha_max": 1e9}


def profile(name: str, **limits: float) -> Any:
    return named_profile(name).with_values(**limits)


def drive_one(robot: Any, integration: str, v: float, omega: float, duration: float = 10.0) -> np.ndarray:
    """The poses (T, 3) of one robot from the origin, heading 0, under the reference (v, omega)."""
    sc = Scenario(
        world=named_world("empty"), robot=robot, team=Team(poses=((0.0, 0.0, 0.0),), targets=(-1,)),
        reference=ConstantReference(v, omega),
        automaton=single_mode(Mode("go", (Term("drive", (("v", 0.0),)),))),
        dynamics=integration, duration=duration,  # type: ignore[arg-type]
    )  # fmt: skip
    return np.asarray(fctl.simulate(sc).poses)[:, 0, :]


def circle_fit(xy: np.ndarray) -> tuple[float, float, float]:
    """Centre (cx, cy) and radius of the least-squares circle through points (M, 2)."""
    a = np.column_stack([2 * xy[:, 0], 2 * xy[:, 1], np.ones(len(xy))])
    b = (xy**2).sum(axis=1)
    cx, cy, c = np.linalg.lstsq(a, b, rcond=None)[0]
    return float(cx), float(cy), float(np.sqrt(c + cx**2 + cy**2))


def command(v: Any, omega: Any, vy: Any = 0.0, n: int = 1) -> DriveCommand:
    def arr(x: Any) -> np.ndarray:
        return np.array(np.broadcast_to(np.asarray(x, dtype=float), (n,)))

    return DriveCommand(arr(v), arr(omega), arr(vy))
