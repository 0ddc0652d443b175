"""Distance-based formation control: the gradient of sum (|p_i - p_j|^2 - d_ij^2)^2 / 4.

    u_i = -k sum_j a_ij (|z_ij|^2 - d_ij^2) z_ij,   z_ij = p_i - p_j

a velocity of each robot in its own frame: z_ij is minus the ``relpos`` reading in the body
frame, so no robot needs a common heading (the law is invariant to each robot's rotation).
d_ij is the link's desired distance (``LinkTable.d``). For an infinitesimally rigid target
(a triangle, a braced square) the distances converge locally exponentially (docs/families.md).

A pair not measured this sample (NaN: out of range, dropped) contributes nothing: the robot
acts on the links it measured. Typical use: ``links 1-2, 2-3, 3-1 d=1``,
``sensor rel = relpos`` and a mode ``distance k=0.5``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from fctl.geometry import FloatArray
from fctl.registry.laws import LawCommand, LawInputs, Param, register_law
from fctl.scenario.links import LinkTable


def distance(rx: FloatArray, ry: FloatArray, links: LinkTable, k: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Body velocities (vx, vy) for measured displacements p_j - p_i (rx, ry) (N, N) in each
    robot's frame, NaN: unmeasured."""
    used = links.linked & np.isfinite(rx) & np.isfinite(ry)
    # With r = p_j - p_i = -z: -(|z|^2 - d^2) z = (|r|^2 - d^2) r.
    gap = np.where(used, rx * rx + ry * ry - links.d * links.d, 0.0)
    return k * np.where(used, gap * rx, 0.0).sum(axis=1), k * np.where(used, gap * ry, 0.0).sum(axis=1)


@register_law(
    "distance",
    params={"k": Param(1.0, "none", "positive", "gain of the distance gradient, 1/(m^2 s)")},
    needs=(),
    error=None,
    command="velocity",
    frame="body",
    links=("d",),
    reads=("relpos", {"frame": "body"}),
    doc="distance-based gradient over the links: u_i = -k sum_j (z_ij . z_ij - d_ij^2) z_ij, own frame",
)
def distance_law(x: LawInputs, p: Mapping[str, FloatArray]) -> LawCommand:
    return distance(x.reading("relpos", "dx"), x.reading("relpos", "dy"), x.graph(), p["k"])
