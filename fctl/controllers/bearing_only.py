"""Bearing-only formation control: each robot moves to align its measured bearings with the
desired ones.

    u_i = -k sum_j a_ij P(g_ij) g*_ij,   P(g) = I - g g^T

a velocity of each robot in the world frame: g_ij = (cos b, sin b) of the bearing b of robot j
measured by robot i's ``bearing`` sensor with ``frame=world`` (a compass: bearings from the
world's x axis), g*_ij the link's desired bearing (``LinkTable.gx``, ``gy``). P(g_ij) g*_ij is
the part of the desired bearing orthogonal to the measured one. For an infinitesimally
bearing-rigid target the formation converges almost globally to one with the desired
bearings; in continuous time the centroid and the scale (root-mean-square distance to the
centroid) are invariant; docs/families.md derives what the sampled law does to each.

A pair not seen this sample (NaN: outside the field of view or range, hidden, dropped)
contributes nothing: the robot acts on the links it sees. Typical use: ``links complete``
with ``shape at ...``, ``sensor cam = bearing frame=world fov=360deg`` and a mode
``bearing k=0.5``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from fctl.geometry import FloatArray
from fctl.registry.laws import LawCommand, LawInputs, Param, register_law
from fctl.scenario.links import LinkTable


def bearing_only(b: FloatArray, links: LinkTable, k: FloatArray) -> tuple[FloatArray, FloatArray]:
    """World velocities (vx, vy) for measured world bearings ``b`` (N, N), NaN: unmeasured."""
    used = links.linked & np.isfinite(b)
    gx, gy = np.cos(b), np.sin(b)
    along = gx * links.gx + gy * links.gy  # g . g*
    # P(g) g* = g* - g (g . g*); the law is minus its sum.
    px = np.where(used, links.gx - gx * along, 0.0)
    py = np.where(used, links.gy - gy * along, 0.0)
    return -k * px.sum(axis=1), -k * py.sum(axis=1)


@register_law(
    "bearing",
    params={"k": Param(1.0, "none", "positive", "gain of the bearing-only law, m/s")},
    needs=(),
    error=None,
    command="velocity",
    frame="world",
    links=("bearing",),
    reads=("bearing", {"frame": "world"}),
    doc="bearing-only control over the links: u_i = -k sum_j P(g_ij) g*_ij, world bearings",
)
def bearing_law(x: LawInputs, p: Mapping[str, FloatArray]) -> LawCommand:
    return bearing_only(x.reading("bearing", "bearing"), x.graph(), p["k"])
