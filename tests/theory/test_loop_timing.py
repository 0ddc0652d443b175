"""The tick loop's clocks: simulated time per tick, and the age of communicated commands.

The theory tests rely on both: a control tick must advance the world by exactly 1 / control_rate
in both dynamics modes, and a follower must act on its target's command of
1 + comm_delay * control_rate ticks ago (one tick of latency, plus the configured delay).
"""

from __future__ import annotations

import numpy as np
import pytest

import fctl
from fctl.controllers import serial
from fctl.scenario.spec import ScheduleReference


@pytest.mark.parametrize("control_rate", [20.0, 50.0, 100.0])
def test_physics_advances_one_control_period_per_tick(make_scenario, control_rate):
    # A lone leader driving straight at 0.2 m/s for 10 s covers 2 m in either dynamics mode (the
    # wheel motors reach speed within a few physics steps: measured 1.990 m at 20 Hz, 1.995 m
    # at 240 Hz physics). 120 Hz physics is 6 substeps of a 20 Hz tick, but 2.4 of a 50 Hz
    # and 1.2 of a 100 Hz one.
    sc = make_scenario(
        [(0.0, 0.0, 0.0)],
        {"serial": {}},
        reference=(0.2, 0.0),
        duration=10.0,
        control_rate=control_rate,
        dynamics="physics",
    )
    r = fctl.simulate(sc)
    assert r.t[-1] == pytest.approx(10.0)
    assert r.poses[-1, 0, 0] == pytest.approx(2.0, rel=0.01)


@pytest.mark.parametrize("comm_delay", [0.0, 0.25, 0.5])
def test_follower_acts_on_the_command_its_target_sent_comm_delay_ago(make_scenario, comm_delay):
    rate = 20.0
    speeds = ScheduleReference(
        ((0.0, 0.05, 0.0), (1.0, 0.2, 0.0), (2.0, 0.1, 0.0), (3.0, 0.3, 0.0), (4.0, 0.15, 0.0))
    )
    sc = make_scenario(
        [(0.0, 0.0, 0.0), (-0.8, 0.1, 0.0)],
        {"serial": {"k": 0.5}},
        reference=speeds,
        duration=6.0,
        control_rate=rate,
        neighbour={"comm_delay": comm_delay},
    )
    r = fctl.simulate(sc)
    lag = 1 + int(round(comm_delay * rate))
    v_leader = r.v[:, 0]
    # What the follower must have used: the leader's command `lag` ticks back (0 before any).
    sent = np.concatenate([np.zeros(lag), v_leader[:-lag]])
    v, _ = serial(r.d_meas[:, 1], r.beta_meas[:, 1], r.gamma_meas[:, 1], sent, 0.8, 0.0, 0.5)
    np.testing.assert_allclose(r.v[:, 1], v, atol=1e-12)
