"""The paper's control laws and the formation families' (``consensus``, ``distance``,
``bearing_only``) as pure, vectorised functions over all robots.

Each law maps relative measurements and parameters (arrays of shape (N,), or (N, N) per pair
for the families' laws) to commands (v, omega), or velocities (vx, vy), of shape (N,). None of them touches PyBullet; none loops over robots. Singular
states are saturated here, so no NaN or inf leaves this package.
"""

from fctl.controllers.avoid import avoid
from fctl.controllers.bearing_only import bearing_only
from fctl.controllers.blend import BlendWeights, blend_weights
from fctl.controllers.consensus import consensus
from fctl.controllers.distance import distance
from fctl.controllers.parallel import parallel, parallel_eq10
from fctl.controllers.saturate import saturate
from fctl.controllers.serial import serial

__all__ = [
    "BlendWeights",
    "avoid",
    "bearing_only",
    "blend_weights",
    "consensus",
    "distance",
    "parallel",
    "parallel_eq10",
    "saturate",
    "serial",
]
