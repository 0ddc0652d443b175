"""A user's own formation law, loaded by a mission with `use "laws/pursuit.py"`.

Pure pursuit with speed matching: each follower steers its heading onto its target's bearing
(rotated by beta0) and closes the distance to d0 along it,

    v = v_T + k_d (d cos(beta - beta0) - d0),    omega = k_beta wrap(beta - beta0),

using the same measurements as eq. (3) (d, beta, and the target's communicated speed) but not
the target's heading. Behind a target driving straight it settles at (d0, beta0); behind a
turning one it lags, because nothing anticipates the turn. docs/extending.md sweeps it against
eq. (3) in one batch.
"""

from __future__ import annotations

import numpy as np

from fctl.registry import Param, register_law


@register_law(
    "pursuit",
    slot="serial",
    setpoint=True,
    own_rows=True,  # elementwise over robots: a group of runs shares one kernel call
    params={
        "d0": Param(0.8, "length", "positive", "desired distance to the target"),
        "beta0": Param(0.0, "angle", "serial_beta0", "bearing at which the target is held"),
        "k_d": Param(0.5, "none", "positive", "distance gain, 1/s"),
        "k_beta": Param(1.0, "none", "positive", "bearing gain, 1/s"),
    },
    doc="pure pursuit with speed matching: steer onto the target, close the distance to d0",
)
def pursuit(x, p):  # type: ignore[no-untyped-def]
    error = np.angle(np.exp(1j * (x.beta - p["beta0"])))  # wrapped to (-pi, pi]
    v = x.v_target + p["k_d"] * (x.d * np.cos(x.beta - p["beta0"]) - p["d0"])
    omega = p["k_beta"] * error
    return v, omega
