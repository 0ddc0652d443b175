"""``bearing``: the bearing of every other robot in view (bearing-only, camera-like), no distance.

Entry [i, j] of ``bearing`` is the angle from robot i's heading (``frame=body``, the default)
or from the world's x axis (``frame=world``: a robot with a compass) to the line from its sensor
mount to robot j's centre, counter-clockwise positive, plus zero-mean Gaussian noise of standard
deviation ``noise``, wrapped to (-pi, pi]; NaN where robot i measured nothing of j this sample:
j outside the field of view (true bearing beyond ``fov / 2`` either side of the heading, in
either frame) or beyond ``range`` (true distance from the mount), the pair lost (probability
``dropout``, per pair) or, with ``line_of_sight`` on (the default: a camera does not see
through walls), j hidden. The noise and dropout of every pair are drawn every sample, measured
or not.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from fctl.geometry import FloatArray, wrap
from fctl.registry.sensors import (
    Field,
    Sample,
    SensorSetting,
    SensorSetup,
    Settings,
    register_sensor,
)
from fctl.sensing.pairs import BoolArray, Pairs, dropped, from_mount, los_rays, near, visible


def _in_view(setup: SensorSetup, s: Settings, poses: FloatArray, pairs: Pairs) -> tuple[FloatArray, BoolArray]:
    d, bearing = from_mount(setup, poses, pairs)
    return bearing, (d <= pairs.obs(s["range"])) & (np.abs(bearing) <= pairs.obs(s["fov"]) / 2)


def rays(setup: SensorSetup, s: Settings, poses: FloatArray) -> tuple[FloatArray, FloatArray] | None:
    pairs = near(setup, s, poses)
    return los_rays(setup, s, poses, _in_view(setup, s, poses, pairs)[1], pairs)


def read(setup: SensorSetup, s: Settings, sample: Sample) -> Mapping[str, np.ndarray]:
    pairs = near(setup, s, sample.poses)
    z = pairs.normal(sample.rng)
    lost = dropped(sample.rng, s, pairs)
    bearing, inside = _in_view(setup, s, sample.poses, pairs)
    measured = visible(setup, s, inside, sample.hit_body, pairs) & ~lost
    world = pairs.obs(s["frame"] == "world")
    value = wrap(np.where(world, bearing + pairs.obs(sample.poses[:, 2]), bearing) + pairs.obs(s["noise"]) * z)
    return {"bearing": pairs.fill(measured, value), "count": pairs.count(measured)}


register_sensor(
    "bearing",
    read=read,
    rays=rays,
    settings={
        "fov": SensorSetting(math.radians(120.0), "angle", "fov", doc="field of view, centred on the heading"),
        "range": SensorSetting(5.0, "length", "positive", doc="farthest robot seen (true distance)"),
        "noise": SensorSetting(0.0, "angle", "nonnegative", doc="standard deviation of each bearing's noise"),
        "dropout": SensorSetting(0.0, rule="fraction", doc="probability that one pair's sample is lost"),
        "line_of_sight": SensorSetting(True, doc="see only robots whose sight line is clear"),
        "frame": SensorSetting("body", choices=("body", "world"), doc="bearings from the robot's heading or from the world's x axis (a compass)"),
    },
    fields={
        "bearing": Field("angle", per="other", doc="bearing of each robot in the robot's or the world's frame (NaN: not seen)"),
        "count": Field(doc="how many robots were seen this sample"),
    },
    doc="bearing to every robot in the field of view (bearing-only, camera-like), no distance",
)
