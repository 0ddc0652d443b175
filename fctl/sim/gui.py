"""Watching a run live in PyBullet's GUI (``fctl run --gui``), where a display exists.

The simulation is the same run as without the GUI (same seed, duration, dynamics, outputs and
expectations); this module only supplies the GUI connection and a per-tick observer that moves the camera with the formation, shows time and modes as debug
text, and paces the loop to ``speed`` times real time.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from fctl.engine.observers import Frame, Observer
from fctl.errors import FctlError


class GuiView:
    def __init__(self, speed: float) -> None:
        if not speed > 0:
            raise FctlError(f"--speed must be positive, got {speed}")
        self.speed = speed
        self.client = -1
        self.text_id = -1
        self.start = time.monotonic()

    def connect(self, timestep: float, solver_iterations: int) -> int:
        from fctl.sim.quiet import import_pybullet

        p = import_pybullet()

        client = p.connect(p.GUI)
        if client < 0:
            raise FctlError("PyBullet could not open its GUI (is a display available?)")
        p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=client)
        p.setGravity(0.0, 0.0, -9.81, physicsClientId=client)
        p.setPhysicsEngineParameter(
            fixedTimeStep=timestep,
            numSolverIterations=solver_iterations,
            deterministicOverlappingPairs=1,
            physicsClientId=client,
        )
        self.client = client
        self.start = time.monotonic()
        return client

    def observer(self) -> Observer:
        """The per-tick hook of this view, for ``Simulation(observers=...)``."""
        return _GuiObserver(self)

    def __call__(self, t: float, poses: np.ndarray, modes: list[str]) -> None:
        from fctl.sim.quiet import import_pybullet

        p = import_pybullet()

        centre = poses[:, :2].mean(axis=0)
        spread = float(np.ptp(poses[:, :2], axis=0).max()) if len(poses) > 1 else 1.0
        p.resetDebugVisualizerCamera(
            cameraDistance=max(2.0, 1.5 * spread),
            cameraYaw=0.0,
            cameraPitch=-60.0,
            cameraTargetPosition=(float(centre[0]), float(centre[1]), 0.0),
            physicsClientId=self.client,
        )
        counts: dict[str, int] = {}
        for m in modes:
            counts[m] = counts.get(m, 0) + 1
        label = f"t = {t:6.1f} s   " + "  ".join(f"{m}: {c}" for m, c in counts.items())
        kwargs: dict[str, Any] = {"physicsClientId": self.client}
        if self.text_id >= 0:
            kwargs["replaceItemUniqueId"] = self.text_id
        self.text_id = p.addUserDebugText(
            label, (float(centre[0]), float(centre[1]), 1.0), textColorRGB=(0, 0, 0), **kwargs
        )
        ahead = t / self.speed - (time.monotonic() - self.start)
        if ahead > 0:
            time.sleep(ahead)


class _GuiObserver(Observer):
    def __init__(self, view: GuiView) -> None:
        self.view = view
        self.names: list[str] = []

    def start(self, sim: Any) -> None:
        self.names = sim.mode_names

    def tick(self, frame: Frame) -> None:
        self.view(frame.t, frame.poses, [self.names[m] for m in frame.mode.tolist()])
