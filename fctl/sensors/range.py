"""``range``: the distance to every other robot in range (range-only, UWB-like), no bearing.

Entry [i, j] of ``d`` is the distance from robot i's sensor mount to robot j's centre, plus
``bias`` and zero-mean Gaussian noise of standard deviation ``noise``, floored at zero; NaN where
robot i measured nothing of j this sample: j beyond ``range`` (true distance), the pair lost
(probability ``dropout``, drawn per pair) or, with ``line_of_sight`` on, j hidden (the sight
line's first hit is not j's body), j without the sensor (``fitted=off``: two-way ranging needs
a radio at both ends), and on the diagonal. There is no field of view: a UWB radio
hears every direction and, by default, through obstacles. The noise and dropout of every pair
are drawn every sample, measured or not, so that a setting changes which pairs are kept, never
the numbers of those that are.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from fctl.geometry import FloatArray
from fctl.registry.sensors import (
    Field,
    Sample,
    SensorSetting,
    SensorSetup,
    Settings,
    register_sensor,
)
from fctl.sensing.pairs import BoolArray, Pairs, dropped, from_mount, los_rays, near, visible


def _in_range(setup: SensorSetup, s: Settings, poses: FloatArray, pairs: Pairs) -> tuple[FloatArray, BoolArray]:
    # Two-way ranging needs a radio at both ends: a robot without one is not measured either.
    d, _ = from_mount(setup, poses, pairs)
    return d, (d <= pairs.obs(s["range"])) & pairs.tgt(s["fitted"])


def rays(setup: SensorSetup, s: Settings, poses: FloatArray) -> tuple[FloatArray, FloatArray] | None:
    pairs = near(setup, s, poses)
    return los_rays(setup, s, poses, _in_range(setup, s, poses, pairs)[1], pairs)


def read(setup: SensorSetup, s: Settings, sample: Sample) -> Mapping[str, np.ndarray]:
    pairs = near(setup, s, sample.poses)
    z = pairs.normal(sample.rng)
    lost = dropped(sample.rng, s, pairs)
    d, inside = _in_range(setup, s, sample.poses, pairs)
    measured = visible(setup, s, inside, sample.hit_body, pairs) & ~lost
    value = np.maximum(d + pairs.obs(s["bias"]) + pairs.obs(s["noise"]) * z, 0.0)
    return {"d": pairs.fill(measured, value), "count": pairs.count(measured)}


register_sensor(
    "range",
    read=read,
    rays=rays,
    settings={
        "range": SensorSetting(5.0, "length", "positive", doc="farthest robot measured (true distance)"),
        "noise": SensorSetting(0.0, "length", "nonnegative", doc="standard deviation of each distance's noise"),
        "bias": SensorSetting(0.0, "length", doc="added to every distance"),
        "dropout": SensorSetting(0.0, rule="fraction", doc="probability that one pair's sample is lost"),
        "line_of_sight": SensorSetting(False, doc="measure only robots whose sight line is clear"),
    },
    fields={
        "d": Field("length", per="other", doc="distance from the sensor to each robot's centre (NaN: not measured)"),
        "count": Field(doc="how many robots were measured this sample"),
    },
    doc="distance to every robot in range (range-only, UWB-like), no field of view",
)
