"""``position``: a robot's own position in the world (GPS-like), optionally its heading.

Each sample is the true (x, y) plus zero-mean Gaussian noise of standard deviation ``noise`` on
each axis (and the heading plus ``noise_theta``, wrapped to (-pi, pi], when ``heading`` is on).
A sample is lost with probability ``dropout``: the reading then holds the last one and
``fresh`` is false. The noise of every sample is drawn whether or not it is lost, so that the
dropout rate changes which samples are kept, never the numbers of those that are.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from fctl.geometry import wrap
from fctl.registry.sensors import (
    Field,
    Sample,
    SensorSetting,
    SensorSetup,
    Settings,
    register_sensor,
)


def read(setup: SensorSetup, s: Settings, sample: Sample) -> Mapping[str, np.ndarray]:
    poses, prev, rng = sample.poses, sample.previous, sample.rng
    z = rng.normal(0.0, 1.0, (setup.n, 3))
    kept = rng.random(setup.n) >= s["dropout"]
    x = poses[:, 0] + s["noise"] * z[:, 0]
    y = poses[:, 1] + s["noise"] * z[:, 1]
    theta = np.where(s["heading"], wrap(poses[:, 2] + s["noise_theta"] * z[:, 2]), np.nan)
    return {
        "x": np.where(kept, x, prev["x"]),
        "y": np.where(kept, y, prev["y"]),
        "theta": np.where(kept, theta, prev["theta"]),
        "fresh": kept,
    }


register_sensor(
    "position",
    read=read,
    settings={
        "noise": SensorSetting(0.0, "length", "nonnegative", doc="standard deviation of each coordinate's noise"),
        "heading": SensorSetting(False, doc="also measure the heading"),
        "noise_theta": SensorSetting(0.0, "angle", "nonnegative", doc="standard deviation of the heading's noise"),
        "dropout": SensorSetting(0.0, rule="fraction", doc="probability that a sample is lost"),
    },
    fields={
        "x": Field("length", doc="measured x in the world frame"),
        "y": Field("length", doc="measured y in the world frame"),
        "theta": Field("angle", doc="measured heading (NaN unless heading=on)"),
        "fresh": Field(flag=True, doc="this sample was received (false: the reading is held)"),
    },
    doc="own position in the world frame (GPS-like), optionally the heading",
)
