"""The paper's control laws as pure, vectorised functions over all robots.

Each law maps relative measurements and parameters (arrays of shape (N,)) to commands
(v, omega) of shape (N,). None of them touches PyBullet; none loops over robots. Singular
states are saturated here, so no NaN or inf leaves this package.
"""

from fctl.controllers.avoid import avoid
from fctl.controllers.blend import BlendWeights, blend_weights
from fctl.controllers.parallel import parallel, parallel_eq10
from fctl.controllers.saturate import saturate
from fctl.controllers.serial import serial

__all__ = [
    "BlendWeights",
    "avoid",
    "blend_weights",
    "parallel",
    "parallel_eq10",
    "saturate",
    "serial",
]
