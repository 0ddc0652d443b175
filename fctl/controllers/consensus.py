"""Displacement-based formation control (consensus on p - c) over the mission's links.

    u_i = k sum_j a_ij ((p_j - p_i) - (c_j - c_i))

a velocity of each robot in the world frame: p_j - p_i from the robot's ``relpos`` sensor
(``frame=world``: the robots share a heading reference), c_j - c_i the link's desired
displacement (``LinkTable.dx``, ``dy``). Stacked over the team, p' = -k L (p - c) with L the
graph Laplacian, so for a connected undirected graph the error e = p - c - mean(p - c) decays
along each eigenvector of L at the rate k lambda; sampled with zero-order hold at dt, each
component is multiplied by 1 - k lambda dt per tick (docs/families.md).

A pair the sensor did not measure this sample (NaN: out of range, dropped) contributes
nothing: the robot acts on the links it measured, which is how a sensor's limits thin the
graph. Typical use: ``links ring`` with ``shape at ...``, ``sensor mocap = relpos frame=world``
and a mode ``consensus k=0.5``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from fctl.geometry import FloatArray
from fctl.registry.laws import LawCommand, LawInputs, Param, register_law
from fctl.scenario.links import LinkTable


def consensus(rx: FloatArray, ry: FloatArray, links: LinkTable, k: FloatArray) -> tuple[FloatArray, FloatArray]:
    """World velocities (vx, vy) for measured displacements (rx, ry) (N, N), NaN: unmeasured."""
    used = links.linked & np.isfinite(rx) & np.isfinite(ry)
    ex = np.where(used, rx - links.dx, 0.0)
    ey = np.where(used, ry - links.dy, 0.0)
    return k * ex.sum(axis=1), k * ey.sum(axis=1)


@register_law(
    "consensus",
    params={"k": Param(1.0, "none", "positive", "gain of the displacement consensus, 1/s")},
    needs=(),
    error=None,
    command="velocity",
    frame="world",
    links=("dx", "dy"),
    reads=("relpos", {"frame": "world"}),
    doc="displacement-based consensus over the links: u_i = k sum_j ((p_j - p_i) - (c_j - c_i))",
)
def consensus_law(x: LawInputs, p: Mapping[str, FloatArray]) -> LawCommand:
    return consensus(x.reading("relpos", "dx"), x.reading("relpos", "dy"), x.graph(), p["k"])
