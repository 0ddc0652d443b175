"""``relpos``: the displacement p_j - p_i of every other robot in range (relative position:
motion capture, or positions exchanged by radio).

Entries [i, j] of ``dx`` and ``dy`` are robot j's centre less robot i's, in robot i's frame
(``frame=body``, x ahead, y to the left) or the world's (``frame=world``), each plus zero-mean
Gaussian noise of standard deviation ``noise`` in that frame; NaN where robot i measured nothing
of j this sample: j beyond ``range`` (true distance between the centres: the quantity measured,
not a sensor's view, so no mount and no line of sight) or the pair lost (probability
``dropout``, per pair), and on the diagonal. The noise and dropout of every pair are drawn every
sample, measured or not.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from fctl.registry.sensors import (
    Field,
    Sample,
    SensorSetting,
    SensorSetup,
    Settings,
    register_sensor,
)
from fctl.sensing.pairs import count, dropped, gate


def read(setup: SensorSetup, s: Settings, sample: Sample) -> Mapping[str, np.ndarray]:
    n, poses = setup.n, sample.poses
    z = sample.rng.normal(0.0, 1.0, (2, n, n))
    lost = dropped(sample.rng, n, s)
    wx = poses[None, :, 0] - poses[:, None, 0]
    wy = poses[None, :, 1] - poses[:, None, 1]
    measured = gate(s, np.hypot(wx, wy) <= s["range"][:, None]) & ~lost
    c, sn = np.cos(poses[:, 2, None]), np.sin(poses[:, 2, None])
    world = (s["frame"] == "world")[:, None]
    dx = np.where(world, wx, c * wx + sn * wy) + s["noise"][:, None] * z[0]
    dy = np.where(world, wy, c * wy - sn * wx) + s["noise"][:, None] * z[1]
    return {"dx": np.where(measured, dx, np.nan), "dy": np.where(measured, dy, np.nan), "count": count(measured)}


register_sensor(
    "relpos",
    read=read,
    settings={
        "range": SensorSetting(5.0, "length", "positive", doc="farthest robot measured (distance between centres)"),
        "noise": SensorSetting(0.0, "length", "nonnegative", doc="standard deviation of each coordinate's noise"),
        "dropout": SensorSetting(0.0, rule="fraction", doc="probability that one pair's sample is lost"),
        "frame": SensorSetting("body", choices=("body", "world"), doc="the frame of dx, dy: the robot's or the world's"),
    },
    fields={
        "dx": Field("length", per="other", doc="x of each robot's displacement p_j - p_i (NaN: not measured)"),
        "dy": Field("length", per="other", doc="y of each robot's displacement p_j - p_i (NaN: not measured)"),
        "count": Field(doc="how many robots were measured this sample"),
    },
    doc="displacement p_j - p_i of every robot in range, in the robot's or the world's frame",
)
