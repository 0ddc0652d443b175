"""``fctl.Simulation``: the step API is the run, bit for bit; commands, observations, errors."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fctl
from fctl.engine import Observer, Simulation
from fctl.errors import FctlError

ROOT = Path(__file__).resolve().parents[2]
FIG7 = ROOT / "missions" / "paper" / "fig7_switching.mission"
OUTPUTS = ("trajectory.csv", "events.jsonl")


def _fctl(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "fctl", *args], capture_output=True, text=True, cwd=cwd, timeout=600)


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
def test_fig7_stepped_is_byte_identical_to_fctl_run(tmp_path: Path, dynamics: str) -> None:
    r = _fctl("run", str(FIG7), "--seed", "3", "--dynamics", dynamics, "--no-plots", "--out", str(tmp_path / "cli"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    compiled = fctl.compile(FIG7, {"seed": "3"})
    import dataclasses

    scenario = dataclasses.replace(compiled.scenario, dynamics=dynamics)
    # fctl run adds these to the summary; the trajectory and events do not depend on them.
    sim = Simulation(scenario, out_dir=tmp_path / "stepped", keep_arrays=False)
    obs = sim.reset()
    steps = 0
    while not sim.done:
        assert obs.t == pytest.approx(steps / scenario.timing.control_rate)
        obs = sim.step()
        steps += 1
    sim.close()
    assert steps == round(scenario.duration * scenario.timing.control_rate)
    for name in OUTPUTS:
        cli = (tmp_path / "cli" / name).read_bytes()
        assert cli, name
        assert (tmp_path / "stepped" / name).read_bytes() == cli, name


def _pair(make_scenario, **kw):
    return make_scenario(
        [(0.0, 0.0, 0.0), (-0.8, 0.3, 0.0)], {"serial": {"k": 0.5}}, reference=(0.2, 0.0), duration=4.0, **kw
    )


def test_commands_override_the_automaton_and_are_saturated(make_scenario) -> None:
    sc = _pair(make_scenario, profile="diffdrive")
    sim = Simulation(sc)
    sim.reset()
    v_max = sc.robot.v_max
    while not sim.done:
        sim.step({2: (10.0 * v_max, 0.0)})
    res = sim.close()
    # Robot 2 was driven straight ahead at the profile's top speed, not at 10x it.
    v2 = res.v[:-1, 1]
    assert np.all(v2 <= v_max + 1e-12)
    assert v2[-1] == pytest.approx(v_max)
    assert np.allclose(res.poses[:, 1, 2], 0.0, atol=1e-12)
    # The leader still follows its reference.
    assert np.allclose(res.v[5:-1, 0], 0.2)


def test_nan_rows_leave_the_automaton_in_charge(make_scenario) -> None:
    sc = _pair(make_scenario)
    free = fctl.simulate(sc)
    sim = Simulation(sc)
    sim.reset()
    while not sim.done:
        sim.step(np.full((2, 2), np.nan))
    res = sim.close()
    assert np.array_equal(res.poses, free.poses)


def test_observation_holds_sensed_values_and_marked_ground_truth(make_scenario) -> None:
    sc = _pair(make_scenario, dynamics="kinematic", neighbour={"fov": np.radians(240.0)})
    sim = Simulation(sc, observe_neighbours=True)
    obs = sim.reset()
    assert obs.tick == 0 and obs.t == 0.0
    assert obs.target.lost.tolist() == [False, False]
    d_true = float(np.hypot(0.8, 0.3))
    assert obs.target.d[1] == pytest.approx(d_true)
    assert obs.truth.d[1] == pytest.approx(d_true)
    assert obs.neighbours is not None
    # Robot 2 sees robot 1 ahead; robot 1 does not see robot 2, which is behind it at a
    # bearing of about 160 degrees, outside its 240-degree field of view (+-120).
    assert obs.neighbours.ids[1, 0] == 0 and obs.neighbours.mask[1].sum() == 1
    assert obs.neighbours.mask[0].sum() == 0
    assert obs.mode_names == ("test",)
    assert obs.proposed.shape == (2, 2) and obs.obstacle.ranges.shape[0] == 2
    sim.close()


def test_bad_commands_are_refused_with_the_field_named(make_scenario) -> None:
    sim = Simulation(_pair(make_scenario))
    sim.reset()
    with pytest.raises(FctlError, match="commands"):
        sim.step({3: (0.1, 0.0)})
    with pytest.raises(FctlError, match="shape"):
        sim.step(np.zeros((3, 2)))
    sim.close()
    with pytest.raises(FctlError):
        sim.step()


def test_reset_with_a_seed_replays_the_same_run(make_scenario) -> None:
    sc = _pair(make_scenario, neighbour={"noise_d": 0.02})
    sim = Simulation(sc)
    runs = []
    for _ in range(2):
        sim.reset(seed=11)
        while not sim.done:
            sim.step()
        runs.append(sim.close().poses)
    assert np.array_equal(runs[0], runs[1])
    sim.reset(seed=12)
    while not sim.done:
        sim.step()
    assert not np.array_equal(sim.close().poses, runs[0])


def test_observers_see_every_tick_and_event(make_scenario) -> None:
    class Count(Observer):
        ticks = 0
        finished = False

        def tick(self, frame) -> None:
            Count.ticks += 1

        def finish(self, summary, scene) -> None:
            Count.finished = summary["complete"]

    sc = _pair(make_scenario)
    Simulation(sc, observers=[Count()]).run()
    assert Count.ticks == round(sc.duration * sc.timing.control_rate) + 1
    assert Count.finished is True


def test_closing_early_marks_the_run_incomplete(make_scenario, tmp_path: Path) -> None:
    import json

    sim = Simulation(_pair(make_scenario), out_dir=tmp_path)
    sim.reset()
    for _ in range(10):
        sim.step()
    res = sim.close()
    summary = json.loads((tmp_path / "summary.json").read_text())
    # Ten ticks were commanded (t = 0 .. 0.45 s); the eleventh, where the run stopped, is
    # recorded as a run's last tick is: the results end at the current pose (t = 0.5 s).
    assert summary["complete"] is False and res.summary["ticks"] == 11
    assert summary["simulated_time"] == pytest.approx(10 / 20.0)
    assert len(res.t) == 11 and res.t[-1] == pytest.approx(0.5)


def test_a_ticks_rays_outlive_it_only_for_an_observer_that_reads_them() -> None:
    """An observer that reads Frame.cast keeps every tick's rays as they were cast; without one
    the kernel joins them into buffers it reuses, and the run is the same bit for bit."""

    class Rays(Observer):  # reads_cast, as every observer fctl does not know
        def __init__(self) -> None:
            self.kept: list[tuple[np.ndarray, np.ndarray]] = []

        def tick(self, frame) -> None:
            if frame.cast is not None:
                self.kept.append((frame.cast.request.starts, frame.cast.request.starts.copy()))

    class Quiet(Observer):
        reads_cast = False

    sc = fctl.compile(ROOT / "missions" / "paper" / "fig7_switching.mission", {"duration": "3"}).scenario
    reader = Rays()
    kept = Simulation(sc, observers=[reader])
    kept.run()
    assert kept.kernel.keep_rays and len(reader.kept) > 50
    assert all(np.array_equal(starts, copy) for starts, copy in reader.kept)  # none written over
    reused = Simulation(sc, observers=[Quiet()])
    reused.run()
    assert not reused.kernel.keep_rays
    np.testing.assert_array_equal(reused.close().poses, kept.close().poses)


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_the_paper_sensors_rays_are_planned_once_per_pattern_of_sensors_due(kernel: str) -> None:
    """With only the paper's two sensors and no observer keeping rays, each tick's request is
    the one kept for its pattern of sensors due (the obstacle fan every second tick here), its
    rays written in place; the run is the one whose rays are joined afresh each tick."""
    from fctl import fast

    if kernel == "numba" and not fast._load():
        pytest.skip("numba is not installed")

    class Quiet(Observer):
        reads_cast = False

    class Requests(Observer):
        reads_cast = False

        def __init__(self) -> None:
            self.seen: list[int] = []

        def tick(self, frame) -> None:
            if frame.cast is not None:
                self.seen.append(id(frame.cast.request))

    # Long enough for the first robot to meet the passage (convoy -> squeeze on its fan).
    sc = fctl.compile(ROOT / "missions" / "paper" / "fig7_switching.mission", {"duration": "66"}).scenario
    sc = dataclasses.replace(sc, obstacle=dataclasses.replace(sc.obstacle, rate=10.0))
    with fast.using(kernel):
        joined = Simulation(sc, observers=[Observer()])  # reads_cast: the rays joined each tick
        joined.run()
        watched = Requests()
        planned = Simulation(sc, observers=[Quiet(), watched])
        planned.run()
    assert joined.kernel.keep_rays and not planned.kernel.keep_rays
    assert sorted(map(len, planned.kernel._plans)) == [2, 2] and len(set(watched.seen)) == 2  # fan due or not
    a, b = joined.close(), planned.close()
    np.testing.assert_array_equal(a.poses, b.poses)
    for name in ("v", "omega", "d_meas", "beta_meas", "mode"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.events == b.events and any(e.get("to") == "squeeze" for e in b.events)
