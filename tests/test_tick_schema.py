"""The tick schema (fctl.schema): one name, unit and shape per per-robot quantity, from which
trajectory.csv's header, the laws' and guards' inputs, the step API's observation, the
observers' frames and Results all read, checked on real runs through the public API."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fctl.engine.observers import Frame, Observer
from fctl.engine.simulation import Simulation
from fctl.results import load_run
from fctl.results.record import trajectory_columns
from fctl.schema import FIELDS, KEY_COLUMNS, SI_UNITS, TICK_FIELDS, columns, logged, table

ROOT = Path(__file__).resolve().parents[1]
FIG7 = ROOT / "missions" / "paper" / "fig7_switching.mission"
GPS = ROOT / "missions" / "examples" / "gps_gate.mission"

# trajectory.csv's header as every run before the schema wrote it: a contract independent
# checks read, so the table must reproduce it, not the other way round.
HISTORICAL = (
    "t", "robot", "target", "x", "y", "theta", "v", "omega", "mode", "d", "beta", "gamma",
    "d_meas", "beta_meas", "lost", "d0", "beta0", "obstacle",
)  # fmt: skip


def test_the_header_is_the_historical_one_with_vy_after_omega_for_a_holonomic_team() -> None:
    assert columns() == trajectory_columns() == HISTORICAL
    lateral = trajectory_columns(True)
    assert lateral[: lateral.index("vy")] == HISTORICAL[: HISTORICAL.index("omega") + 1]
    assert tuple(c for c in lateral if c != "vy") == HISTORICAL


def test_every_field_has_one_name_a_known_dimension_and_at_most_one_column() -> None:
    names = [f.name for f in TICK_FIELDS]
    assert len(names) == len(set(names)) == len(FIELDS)
    cols = [f.column for f in TICK_FIELDS if f.column]
    assert len(cols) == len(set(cols)) and not set(cols) & set(KEY_COLUMNS)
    for f in TICK_FIELDS:
        assert f.dim in SI_UNITS, f.name
        assert f.doc, f.name
        assert f.column is None or f.per == "robot", f.name  # a CSV row is one robot's
        assert (f.unit == "") == (f.kind != "float" or f.dim == "none"), f.name
    assert FIELDS["d_meas"].unit == "m" and FIELDS["omega"].unit == "rad/s" and FIELDS["obstacle_ranges"].per == "ray"


def test_the_architecture_doc_shows_the_table() -> None:
    assert table() in (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")


class _States(Observer):
    reads_cast = False

    def __init__(self) -> None:
        self.frames: list[Frame] = []

    def tick(self, frame: Frame) -> None:
        self.frames.append(frame)


def test_the_laws_guards_and_observation_read_the_ticks_own_arrays() -> None:
    sim = Simulation.from_mission(FIG7, {"duration": "2s", "obstacle.noise": "0.01"})
    obs = sim.reset()
    state, x = sim.state, sim.proposal.inputs
    # The laws' inputs are the state's arrays themselves (no copy, no second computation).
    pairs = {
        "d": "d_meas", "beta": "beta_meas", "gamma": "gamma_meas", "lost": "lost", "v_target": "v_target",
        "omega_target": "omega_target", "alpha": "obstacle_alpha", "contour_seen": "obstacle_engaged",
        "obstacle_ranges": "obstacle_ranges", "obstacle_hit": "obstacle_hit",
    }  # fmt: skip
    for attr, name in pairs.items():
        assert getattr(x, attr) is state[name], attr
    assert state.grid("d_meas").shape == (1, sim.n) and state.grid("obstacle_ranges").shape[:2] == (1, sim.n)
    # The observation is a copy of the same numbers.
    np.testing.assert_array_equal(obs.target.d, state["d_meas"])
    np.testing.assert_array_equal(obs.obstacle.alpha, state["obstacle_alpha"])
    np.testing.assert_array_equal(obs.proposed[:, 0], state["proposed_v"])
    np.testing.assert_array_equal(obs.setpoint[:, 1], state["beta0"])
    np.testing.assert_array_equal(obs.truth.d, state["d"])
    assert obs.target.d is not state["d_meas"]
    sim.close()


def test_frames_trajectory_and_results_are_the_states_of_the_ticks(tmp_path: Path) -> None:
    seen = _States()
    sim = Simulation.from_mission(FIG7, {"duration": "1s"}, out_dir=tmp_path / "run", observers=[seen])
    results = sim.run()
    assert len(seen.frames) == len(results.t) == 21
    for k, frame in enumerate(seen.frames):
        state = frame.state
        assert frame.v is state["v"] and frame.mode is state["mode"] and frame.poses is state.poses
        np.testing.assert_array_equal(results.v[k], state["v"])
        np.testing.assert_array_equal(results.d_meas[k], state["d_meas"])
        np.testing.assert_array_equal(results.d[k], state["d"])
        np.testing.assert_array_equal(results.mode[k], state["mode"])
    run = load_run(tmp_path / "run")
    for f in logged():  # every logged field is a (T, N) array of RunData under its column's name
        assert np.shape(getattr(run, f.column)) == (21, sim.n), f.name
    last = seen.frames[-1].state
    np.testing.assert_array_equal(run.x[-1], last["x"])
    np.testing.assert_array_equal(run.omega[-1], last["omega"])
    followers = np.array(sim.scenario.team.targets) >= 0
    np.testing.assert_array_equal(run.d0[-1], np.where(followers, last["d0"], 0.0))


def test_a_registered_sensors_fields_join_the_schema_from_the_registration() -> None:
    sim = Simulation.from_mission(GPS, {"duration": "1s"})
    sim.reset()
    fields = {f.name: f for f in sim.schema}
    assert set(FIELDS) < set(fields)
    gps_x = fields["gps.x"]
    assert gps_x.unit == "m" and gps_x.phase == "sensed" and gps_x.column == "gps.x"
    assert sim.state["gps.x"] is sim.proposal.inputs.sensed["gps.x"]
    sim.close()


def test_asking_for_a_field_of_a_later_phase_or_an_unknown_one_says_so() -> None:
    sim = Simulation.from_mission(FIG7, {"duration": "1s"})
    sim.reset()
    with pytest.raises(KeyError, match="not filled at this phase"):
        sim.state["v"]  # noqa: B018 - the applied commands come with the record of the tick
    with pytest.raises(KeyError, match="not a field"):
        sim.state["speed"]  # noqa: B018
    with pytest.raises(KeyError, match="not a quantity of this run"):
        sim.state["proposed_vy"]  # noqa: B018 - a differential drive moves no sideways
    sim.close()


# A user's law and event that read the tick's state by schema name, not by a typed attribute.
BY_FIELD = '''\
import numpy as np

from fctl.registry import Param, register_event, register_law


@register_law("by_field", slot="serial", params={"k": Param(0.5, rule="positive")})
def by_field(x, p):
    d = x.field("d_meas")
    assert np.array_equal(d, x.d)
    try:
        d[0] = 1.0
    except ValueError:
        pass
    else:
        raise AssertionError("field() gave a writable array")
    return p["k"] * (d - 0.8), np.zeros_like(d)


@register_event("clear_ahead", syntax="clear ahead", describe="clear ahead", doc="no contour in the fan's sight")
def clear_ahead(ctx):
    return ~ctx.obs.field("obstacle_seen")
'''
BY_FIELD_MISSION = """\
use "by_field.py"
world empty
team 2 column spacing=1
integration kinematic
duration 3s
leader v=0.1 omega=0
serial d0=0.8 until clear ahead then by_field k=0.5
"""


@pytest.mark.usefixtures("forget_user_code")
def test_a_users_law_and_event_read_any_field_by_name_read_only(tmp_path: Path) -> None:
    from fctl.cli import main

    (tmp_path / "by_field.py").write_text(BY_FIELD)
    mission = tmp_path / "by_field.mission"
    mission.write_text(BY_FIELD_MISSION)
    assert main(["run", str(mission), "--no-plots", "--quiet", "--out", str(tmp_path / "run")]) == 0
    run = load_run(tmp_path / "run")
    switches = [e for e in run.events if e["kind"] == "transition"]
    assert [(e["robot"], e["guard"], e["t"]) for e in switches] == [(1, "clear ahead", 0.0), (2, "clear ahead", 0.0)]
    # Under by_field the follower closes its distance to 0.8 m: v = 0.5 (d - 0.8) from d = 1.
    assert run.v[1, 1] == pytest.approx(0.5 * (run.d_meas[1, 1] - 0.8), abs=0.02)
