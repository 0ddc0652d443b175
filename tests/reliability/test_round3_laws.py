"""Issue 22, user laws and events under a run: errors named as the user's at any tick (and
SystemExit or an interrupt in set-up no success, no AttributeError), read-only law inputs,
non-finite commands as events and a failed run, huge commands saturated, set-point and error
declarations checked at registration, events that skip robots without a target.

Every user file is written into ``tmp_path`` and loaded by a mission's ``use``; each law and
event gets a name of its own per test (the registries are per process)."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_support import TINY, cli, fctl_process

import fctl
from fctl.controllers import saturate
from fctl.engine import Simulation
from fctl.engine.results import Interrupted
from fctl.registry.events import unregister_event
from fctl.registry.laws import unregister_law

MISSION = """\
use "laws/{stem}.py"

robot {robot}
team 2 line spacing=1
dynamics kinematic
duration 1s
leader v=0 omega=0
neighbour range=100 fov=360deg noise_d=0 noise_beta=0 noise_gamma=0

{body}
"""

# A law parameterised by what it does wrong, from the time it starts doing it. Its value for the
# leader is NaN throughout: a leader's row is replaced by its reference, so it is never checked.
LAW = """\
import numpy as np

from fctl.registry import Param, register_law


@register_law("{name}", slot="serial", params={{"k": Param(1.0)}}{extra})
def law(x, p):
    ones = np.ones(x.d.shape)
    if x.t >= {after}:
{action}
    return np.where(x.d > 0, 0.1, np.nan), 0.0 * ones
"""


@pytest.fixture
def names(request: pytest.FixtureRequest) -> Iterator[str]:
    """A law (and event) name of this test's own, unregistered afterwards."""
    name = "u" + str(abs(hash(request.node.nodeid)) % 10**8)
    yield name
    for drop, entry in ((unregister_law, name), (unregister_event, name), (unregister_event, name + "all")):
        try:
            drop(entry)
        except Exception:  # noqa: BLE001 - not registered by this test
            pass


def _law_mission(
    folder: Path, name: str, action: str, after: float = 0.0, extra: str = "", robot: str = "ideal"
) -> Path:
    (folder / "laws").mkdir(parents=True, exist_ok=True)
    body = "\n".join("        " + line for line in action.splitlines())
    (folder / "laws" / f"{name}.py").write_text(LAW.format(name=name, after=after, action=body, extra=extra))
    path = folder / "m.mission"
    path.write_text(MISSION.format(stem=name, robot=robot, body=f"{name} k=1"))
    return path


def _summary(out: Path) -> dict[str, Any]:
    return json.loads((out / "summary.json").read_text())


def _rows(out: Path, robot: int = 2) -> list[dict[str, str]]:
    with (out / "trajectory.csv").open(newline="") as fh:
        return [r for r in csv.DictReader(fh) if int(r["robot"]) == robot]


def _events(out: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]


# -- item 16: a user law's error is the user's, at any tick ----------------------------------------
@pytest.mark.parametrize("after", [0.0, 0.5], ids=["first-tick", "later-tick"])
def test_a_law_raising_fails_the_run_naming_the_law_its_file_and_the_exception(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str, after: float
) -> None:
    mission = _law_mission(tmp_path, names, 'raise ValueError("boom")', after)
    out = tmp_path / "out"
    r = cli(capsys, "run", mission, "--out", out, "--no-plots")
    assert r.code == 1
    text = r.out + r.err
    assert f"law {names!r}" in text and f"{names}.py" in text and "ValueError: boom" in text
    assert "AttributeError" not in text and "_proposal" not in text
    summary = _summary(out)
    assert summary["complete"] is False
    assert f"law {names!r}" in summary["error"] and "ValueError: boom" in summary["error"]
    # Partial outputs kept: the ticks before the failing one are in trajectory.csv.
    assert len(_rows(out)) == round(after * 20)


def test_an_interrupt_while_the_world_is_built_is_an_interrupt_not_an_attribute_error(tmp_path: Path) -> None:
    from fctl.sim.backend import PyBulletBackend

    class Interrupting(PyBulletBackend):
        def build(self, scenario: Any) -> Any:  # Ctrl-C 1.1-1.7 s into a 1000-robot set-up
            raise KeyboardInterrupt

    sim = Simulation(_tiny(tmp_path), out_dir=tmp_path / "out", backend=Interrupting())
    with pytest.raises(Interrupted, match="set up"):
        sim.run()


def test_an_interrupt_on_the_first_tick_ends_the_run_with_complete_false(tmp_path: Path, names: str) -> None:
    mission = _law_mission(tmp_path, names, "raise KeyboardInterrupt")
    out = tmp_path / "out"
    with pytest.raises(Interrupted):
        Simulation.from_mission(mission, out_dir=out).run()
    assert _summary(out)["complete"] is False


# -- item 6: SystemExit in a law is no success -------------------------------------------------------
def test_a_law_raising_system_exit_fails_the_run_with_a_summary(tmp_path: Path, names: str) -> None:
    mission = _law_mission(tmp_path, names, "raise SystemExit(0)", 0.5)
    r = fctl_process("run", mission, "--out", "out", "--no-plots", cwd=tmp_path)
    assert r.code == 1, r.out + r.err
    assert "SystemExit" in r.err and f"law {names!r}" in r.err
    summary = _summary(tmp_path / "out")
    assert summary["complete"] is False and "SystemExit" in summary["error"]


# -- item 8: a law reads read-only views ----------------------------------------------------------
def test_a_law_writing_into_its_inputs_cannot_change_the_recorded_measurements(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str
) -> None:
    mission = _law_mission(tmp_path, names, "x.d[:] = 1e6", 0.5)
    out = tmp_path / "out"
    r = cli(capsys, "run", mission, "--out", out, "--no-plots")
    assert r.code == 1
    assert "read-only" in r.err and f"law {names!r}" in r.err
    assert all(float(row["d_meas"]) < 10.0 for row in _rows(out))
    assert _summary(out)["complete"] is False


@pytest.mark.parametrize("k", ["1", "1 -> 2 over 1s"], ids=["constant", "ramp"])
def test_a_law_writing_into_its_parameters_cannot_change_the_next_ticks_values(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str, k: str
) -> None:
    # The parameters of a mode without a ramp are kept from tick to tick, so a write would
    # last; a ramp's are new each tick: both are read-only to a law.
    mission = _law_mission(tmp_path, names, 'p["k"][:] = 5.0', 0.5)
    mission.write_text(mission.read_text().replace(f"{names} k=1", f"{names} k={k}"))
    out = tmp_path / "out"
    r = cli(capsys, "run", mission, "--out", out, "--no-plots")
    assert r.code == 1
    assert "read-only" in r.err and f"law {names!r}" in r.err
    assert _summary(out)["complete"] is False


# -- item 9: non-finite commands are an event and a failed run; huge ones saturate ----------------
@pytest.mark.parametrize("bad", ["np.nan", "np.inf", "-np.inf"], ids=["nan", "inf", "-inf"])
def test_a_law_returning_a_non_finite_command_fails_the_run_with_a_numeric_event(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str, bad: str
) -> None:
    mission = _law_mission(tmp_path, names, f"return 0.1 * ones, {bad} * ones", 0.25)
    out = tmp_path / "out"
    r = cli(capsys, "run", mission, "--out", out, "--no-plots")
    assert r.code == 1
    assert "non-finite command" in r.err and f"law {names!r}" in r.err
    numeric = [e for e in _events(out) if e["kind"] == "numeric"]
    assert [(e["robot"], e["t"]) for e in numeric] == [(2, 0.25)]
    assert _summary(out)["complete"] is False


def test_a_huge_command_from_a_law_saturates_instead_of_stopping_the_robot(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str
) -> None:
    mission = _law_mission(tmp_path, names, "return 1e308 * ones, 1e308 * ones", robot="diffdrive")
    out = tmp_path / "out"
    assert cli(capsys, "run", mission, "--out", out, "--no-plots").code == 0
    last = _rows(out)[-1]
    # diffdrive: accel_max 1 m/s^2, so after 1 s the speed has ramped to its saturated value.
    assert float(last["v"]) > 0.1 and float(last["omega"]) > 0.1


def test_a_huge_step_command_saturates_at_the_speed_limit(tmp_path: Path) -> None:
    sim = Simulation(_tiny(tmp_path))
    sim.reset()
    for _ in range(10):
        sim.step({2: (1e308, 0.0)})
    v = sim.close().v
    assert v[-2, 1] == pytest.approx(1e3)  # the ideal robot's v_max, reached at once


@pytest.mark.parametrize(
    ("v", "omega"),
    [(1e308, 0.0), (1e308, 1e308), (-1e308, 3e307)],
    ids=["v", "both", "reverse-turn"],
)
def test_saturation_of_huge_commands_keeps_the_curvature_on_both_kernels(v: float, omega: float) -> None:
    limits = (0.5, 4.0, 16.0, 0.035, 0.15, 1e9, 1e9)  # diffdrive's, unbounded acceleration
    zero = np.zeros(1)
    out_v, out_w = saturate(np.array([v]), np.array([omega]), zero, zero, 0.05, *limits)
    assert np.isfinite(out_v).all() and abs(out_v[0]) > 0.0
    assert out_v[0] * omega == pytest.approx(out_w[0] * v, rel=1e-9)  # omega / v kept
    wheel = (abs(out_v[0]) + abs(out_w[0]) * 0.075) / 0.035
    assert max(abs(out_v[0]) / 0.5, abs(out_w[0]) / 4.0, wheel / 16.0) == pytest.approx(1.0)
    twins = pytest.importorskip("fctl.fast.numba_twins")
    arrays = [np.full(1, x) for x in limits]
    tv, tw = twins.saturate(np.array([v]), np.array([omega]), zero, zero, 0.05, *arrays)
    assert (tv[0], tw[0]) == (out_v[0], out_w[0])


# -- item 10: set-points and error measures -------------------------------------------------------
def test_a_set_point_law_without_d0_and_beta0_is_refused_at_registration(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str
) -> None:
    mission = _law_mission(tmp_path, names, "pass", extra=", setpoint=True")
    r = cli(capsys, "check", mission)
    assert r.code == 2
    assert "setpoint=True" in r.err and "'d0'" in r.err and f"{names}.py:6" in r.err
    assert "Traceback" not in r.err.split("\n")[0]


def _offset_run(tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, extra: str) -> Path:
    mission = _law_mission(tmp_path, name, "pass", extra=extra)
    out = tmp_path / "out"
    assert cli(capsys, "run", mission, "--out", out, "--no-plots").code == 0
    return out


def test_a_law_with_its_own_error_measure_is_measured_against_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str
) -> None:
    out = _offset_run(tmp_path, capsys, names, ', error=lambda p: (1.0 + 0.0 * p["k"], 0.5)')
    rows = _rows(out)
    assert {(float(r["d0"]), float(r["beta0"])) for r in rows} == {(1.0, 0.5)}
    final = _summary(out)["final_errors"]["2"]
    assert final["d"] == pytest.approx(float(rows[-1]["d"]) - 1.0)


def test_a_law_without_an_error_measure_reports_no_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str
) -> None:
    from fctl.metrics import windowed_metrics

    out = _offset_run(tmp_path, capsys, names, ", error=None")
    final = _summary(out)["final_errors"]["2"]
    assert final["position"] is None and final["d"] is None
    assert all(math.isnan(float(r["d0"])) for r in _rows(out))
    metrics = windowed_metrics(out)
    assert metrics["error_rms_window"] is None and metrics["error_max_window"] is None


def test_an_error_measure_on_an_avoidance_law_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str
) -> None:
    mission = _law_mission(tmp_path, names, "pass", extra=", error=None")
    law = tmp_path / "laws" / f"{names}.py"
    law.write_text(law.read_text().replace('slot="serial"', 'slot="avoid"'))
    r = cli(capsys, "check", mission)
    assert r.code == 2 and "tracking law" in r.err


# -- item 26: events that skip robots without a target ---------------------------------------------
EVENT = """\
import numpy as np

from fctl.registry import Arg, register_event


@register_event(
    "{name}",
    syntax="{name} below {{value}}",
    value=Arg("length", "positive", label="{name} below"),
    describe="{name} below {{value:g}}",
    {extra}
)
def {name}(ctx):
    return ctx.obs.d < ctx.event.value
"""


def test_an_event_that_needs_a_target_never_fires_for_the_leader(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str
) -> None:
    (tmp_path / "laws").mkdir()
    (tmp_path / "laws" / f"{names}.py").write_text(
        EVENT.format(name=names, extra="needs_target=True,") + EVENT.format(name=names + "all", extra="")
    )
    switched = {}
    for event in (names, names + "all"):
        mission = tmp_path / f"{event}.mission"
        body = f"serial d0=1 until {event} below 1.2 then parallel d0=1"
        mission.write_text(MISSION.format(stem=names, robot="ideal", body=body))
        out = tmp_path / event
        assert cli(capsys, "run", mission, "--out", out, "--no-plots").code == 0
        switched[event] = {e["robot"] for e in _events(out) if e["kind"] == "transition"}
    assert switched[names] == {2}  # the follower, 1 m beside its target, fires at t = 0
    # Without needs_target (the default, as the built-in events) the leader observes d = 0.
    assert switched[names + "all"] == {1, 2}


def _tiny(folder: Path) -> Any:
    path = folder / "tiny.mission"
    path.write_text(TINY)
    return fctl.compile(path).scenario




# -- items 16, 6 and 8 for events: a user event's error is the user's, its observation read-only ------
# An event that does what it is told from `after` on, and logs what `logged` returns when it fires
# (`describe`: a Python expression, its text).
EVENT_AT = """\
import numpy as np

from fctl.registry import Arg, register_event


def logged(ctx, i):
{logged}


@register_event(
    "{name}",
    syntax="{name} after {{value}}",
    value=Arg("time", "nonnegative", label="{name} after"),
    describe={describe},
    logged=logged,
)
def {name}(ctx):
    if ctx.t >= ctx.event.value:
{action}
    return np.zeros(ctx.n, dtype=bool)
"""


def _indent(text: str, spaces: int) -> str:
    return "\n".join(" " * spaces + line for line in text.splitlines())


def _event_mission(
    folder: Path, name: str, action: str, after: float, logged: str = "return {}", describe: str = ""
) -> Path:
    (folder / "laws").mkdir(parents=True, exist_ok=True)
    describe = describe or repr(name + " after {value:g}")
    user = EVENT_AT.format(name=name, action=_indent(action, 8), logged=_indent(logged, 4), describe=describe)
    (folder / "laws" / f"{name}.py").write_text(user)
    path = folder / "m.mission"
    body = f"serial d0=1 k=1 until {name} after {after:g}s then parallel d0=1"
    path.write_text(MISSION.format(stem=name, robot="ideal", body=body))
    return path


@pytest.mark.parametrize(
    ("action", "after", "raised"),
    [
        ('raise ValueError("boom")', 0.0, "ValueError: boom"),
        ('raise ValueError("boom")', 0.5, "ValueError: boom"),
        ("raise SystemExit(0)", 0.0, "SystemExit: 0"),
        ("raise SystemExit(0)", 0.5, "SystemExit: 0"),
    ],
    ids=["first-tick", "later-tick", "system-exit-first-tick", "system-exit-later-tick"],
)
def test_an_event_raising_fails_the_run_naming_the_event_its_file_and_the_time(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str, action: str, after: float, raised: str
) -> None:
    mission = _event_mission(tmp_path, names, action, after)
    out = tmp_path / "out"
    r = cli(capsys, "run", mission, "--out", out, "--no-plots")
    assert r.code == 1
    message = f"error: the evaluation of event {names!r} ({tmp_path / 'laws' / f'{names}.py'}) raised at t = {after:g} s: {raised}"
    assert message in r.err
    assert "AttributeError" not in r.err and "fctl/automaton" not in r.err  # the user's frames only
    summary = _summary(out)
    assert summary["complete"] is False and summary["error"].startswith(message)
    assert len(_rows(out)) == round(after * 20)  # the ticks before the failing one are kept


@pytest.mark.parametrize(
    ("hook", "what"),
    [({"logged": "return 1 / 0"}, "the logged values"), ({"describe": "lambda event: 1 / 0"}, "the description")],
    ids=["logged", "describe"],
)
def test_an_event_whose_logged_values_or_text_raise_fails_the_run_naming_the_event(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str, hook: dict[str, str], what: str
) -> None:
    # Both run only when a transition fires: here at t = 0.25 s.
    mission = _event_mission(tmp_path, names, "return np.ones(ctx.n, dtype=bool)", 0.25, **hook)
    out = tmp_path / "out"
    r = cli(capsys, "run", mission, "--out", out, "--no-plots")
    assert r.code == 1
    assert f"{what} of event {names!r}" in r.err and "raised at t = 0.25 s: ZeroDivisionError" in r.err
    assert _summary(out)["complete"] is False
    assert len(_rows(out)) == 5


@pytest.mark.parametrize("group", ["1", "2"], ids=["a-process-per-run", "grouped"])
def test_a_batch_records_a_failing_event_s_message_as_the_reason(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, names: str, group: str
) -> None:
    monkeypatch.chdir(tmp_path)  # the workers import the fctl the test does, not one in the folder
    mission = _event_mission(tmp_path, names, "raise SystemExit(0)", 0.5)
    out = tmp_path / "batch"
    r = cli(capsys, "batch", mission, "--seeds", "2", "--group", group, "--jobs", "1", "--no-plots", "--out", out)
    assert r.code == 1
    with (out / "results.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    message = f"error: the evaluation of event {names!r}"
    assert [(row["status"], row["reason"].startswith(message)) for row in rows] == [("failed", True)] * 2
    assert "SystemExit: 0" in rows[0]["reason"]
    for seed in ("seed=0", "seed=1"):
        run = out / "m" / seed
        assert json.loads((run / "run.json").read_text())["reason"].startswith(message)
        assert _summary(run)["complete"] is False and _summary(run)["error"].startswith(message)


@pytest.mark.parametrize(
    "write",
    ["ctx.obs.d[:] = 1e6", "ctx.obs.lost[:] = True", "ctx.obs.obstacle[:] = 0.0", "ctx.in_mode[:] = 1e9"],
    ids=["target-distance", "lost", "obstacle", "time-in-mode"],
)
def test_an_event_writing_into_its_observation_fails_the_run_instead_of_changing_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], names: str, write: str
) -> None:
    mission = _event_mission(tmp_path, names, write, 0.5)
    out = tmp_path / "out"
    r = cli(capsys, "run", mission, "--out", out, "--no-plots")
    assert r.code == 1
    assert "read-only" in r.err and f"event {names!r}" in r.err
    assert _summary(out)["complete"] is False
    rows = _rows(out)
    assert len(rows) == 10 and all(float(row["d_meas"]) < 10.0 and row["lost"] == "0" for row in rows)


# -- item 9 for the Gymnasium env: a huge action saturates ----------------------------------------
@pytest.mark.parametrize(
    ("action", "column", "bound"),
    [((1e308, 0.0), "own.v", "high"), ((-1e308, 0.0), "own.v", "low"), ((0.0, 1e308), "own.omega", "high"), ((0.0, -1e308), "own.omega", "low")],
    ids=["forward", "reverse", "left", "right"],
)
def test_a_huge_env_action_saturates_at_the_robot_s_limits(
    tmp_path: Path, action: tuple[float, float], column: str, bound: str
) -> None:
    pytest.importorskip("gymnasium")
    from fctl.envs import EnvConfig, FormationEnv

    env = FormationEnv(_tiny(tmp_path), robot=2, config=EnvConfig(own_motion=True))
    env.reset(seed=0)
    obs, *_ = env.step(np.array(action))
    index = env.columns.index(column)
    limit = getattr(env.action_space, bound)[index - env.columns.index("own.v")]
    assert obs[index] == pytest.approx(limit) and limit != 0.0  # the robot's v_max / omega_max, not 0
    env.close()
