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
from fctl.sensing.pairs import dropped, gate, near


def read(setup: SensorSetup, s: Settings, sample: Sample) -> Mapping[str, np.ndarray]:
    poses = sample.poses
    pairs = near(setup, s, poses, mounted=False)
    z = pairs.normal(sample.rng, (2,))
    lost = dropped(sample.rng, s, pairs)
    wx = pairs.tgt(poses[:, 0]) - pairs.obs(poses[:, 0])
    wy = pairs.tgt(poses[:, 1]) - pairs.obs(poses[:, 1])
    measured = gate(s, np.hypot(wx, wy) <= pairs.obs(s["range"]), pairs) & ~lost
    c, sn = pairs.obs(np.cos(poses[:, 2])), pairs.obs(np.sin(poses[:, 2]))
    world = pairs.obs(s["frame"] == "world")
    noise = pairs.obs(s["noise"])
    dx = np.where(world, wx, c * wx + sn * wy) + noise * z[0]
    dy = np.where(world, wy, c * wy - sn * wx) + noise * z[1]
    return {"dx": pairs.fill(measured, dx), "dy": pairs.fill(measured, dy), "count": pairs.count(measured)}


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
