"""``neighbour``: the paper's range-bearing sensor, each follower's (d, beta, gamma) of its target.

The engine models it itself (``fctl.sensing.neighbour``: the measurement the paper's laws read,
its lost-target policy, its faults), set by the mission's ``neighbour ...`` section. It is
declared here so that the section's settings (units, range rules, defaults, meaning) come from
one registration, like every sensor's: ``fctl.dsl.schema.SECTION_SPECS["neighbour"]`` is made
from it. There is no ``sensor NAME = neighbour`` instance (it declares no ``read``): the one
measurement of each follower's target is what the laws and the lost-target policy act on; the
built-ins ``range``, ``bearing`` and ``relpos`` measure the other robots.
"""

from __future__ import annotations

from fctl.registry.sensors import SensorSetting, register_sensor
from fctl.scenario.spec import NeighbourSensor
from fctl.sensing.faults import FAULT_SETTINGS

_DEFAULT = NeighbourSensor()

register_sensor(
    "neighbour",
    read=None,
    fields={},
    section=True,
    settings={
        "range": SensorSetting(_DEFAULT.range, "length", "positive", doc="how far the target is seen"),
        "fov": SensorSetting(_DEFAULT.fov, "angle", "fov", doc="field of view, centred on the heading"),
        "noise_d": SensorSetting(_DEFAULT.noise_d, "length", "nonnegative", doc="standard deviation of distance noise"),
        "noise_beta": SensorSetting(_DEFAULT.noise_beta, "angle", "nonnegative", doc="standard deviation of bearing noise"),
        "noise_gamma": SensorSetting(_DEFAULT.noise_gamma, "angle", "nonnegative", doc="standard deviation of heading-difference noise"),
        "bias_d": SensorSetting(_DEFAULT.bias_d, "length", doc="constant distance error"),
        "bias_beta": SensorSetting(_DEFAULT.bias_beta, "angle", doc="constant bearing error"),
        # None: every control tick (Scenario.neighbour_rate resolves it).
        "rate": SensorSetting(_DEFAULT.rate, "rate", "rate", doc="samples per second"),
        "line_of_sight": SensorSetting(_DEFAULT.line_of_sight, doc="obstacles hide the target"),
        "lost": SensorSetting(
            _DEFAULT.lost_policy, choices=("hold", "stop"), field="lost_policy",
            doc="what a follower does while its target is lost",
        ),
        "lost_speed": SensorSetting(
            _DEFAULT.lost_speed_factor, rule="fraction", field="lost_speed_factor",
            doc="speed factor while holding a lost target",
        ),
        "comm_delay": SensorSetting(_DEFAULT.comm_delay, "time", "nonnegative", doc="age of the target's communicated (v, omega)"),
        **FAULT_SETTINGS,
    },
    doc="distance, bearing and heading difference of each follower's target (the paper's sensor; its own section)",
)  # fmt: skip
