"""The tick loop: sense, step the automaton, control, saturate, actuate, step physics, record.

``simulate(scenario)`` runs one scenario and returns a ``Results`` value; with ``out_dir`` it
also streams the run directory (docs/architecture.md). Only this module, ``fctl.sim.build``,
``fctl.sim.dynamics`` and ``fctl.sensing.rays`` touch PyBullet.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl.automaton.step import AutomatonRunner, Observation
from fctl.controllers import blend_weights, saturate
from fctl.errors import FctlError
from fctl.geometry import FloatArray, body_frame_error, relative_state
from fctl.record import RunWriter
from fctl.sensing import rays
from fctl.sensing.neighbour import NeighbourSensorModel
from fctl.sensing.obstacle import ObstacleSensorModel
from fctl.registry.laws import LawInputs, get_law
from fctl.sim.control import blended_command, law_values, set_point, slot_masks
from fctl.sim.leader import LeaderState, reference_command
from fctl.sim.safety import SafetyMonitor
from fctl.sim.spec import Scenario, WaypointReference

PARKED_AFTER = 1.0  # s a parallel-tracking target must stand still before it is reported


class Interrupted(FctlError):
    """The run was stopped (SIGINT/SIGTERM); partial outputs were written and marked."""


@dataclass
class Results:
    """Arrays per control tick (T ticks, N robots) and the run's summary."""

    t: FloatArray
    poses: FloatArray  # (T, N, 3)
    v: FloatArray  # (T, N) applied commands
    omega: FloatArray
    d: FloatArray  # true relative state (T, N)
    beta: FloatArray
    gamma: FloatArray
    d_meas: FloatArray
    beta_meas: FloatArray
    gamma_meas: FloatArray
    lost: NDArray[np.bool_]
    mode: NDArray[np.int64]
    d0: FloatArray
    beta0: FloatArray
    mode_names: list[str]
    targets: tuple[int, ...]
    summary: dict[str, Any]
    events: list[dict[str, Any]] = field(default_factory=list)


class _Recorder:
    """Keeps arrays in memory for the Python API (off for long CLI runs)."""

    def __init__(self, keep: bool) -> None:
        self.keep = keep
        self.data: dict[str, list[np.ndarray]] = {}

    def add(self, **cols: np.ndarray) -> None:
        if not self.keep:
            return
        for k, v in cols.items():
            self.data.setdefault(k, []).append(np.array(v, copy=True))

    def stacked(self, key: str, shape: tuple[int, ...], dtype: Any = float) -> np.ndarray:
        rows = self.data.get(key)
        if not rows:
            return np.zeros((0, *shape), dtype=dtype)
        return np.stack(rows)


def _every(control_rate: float, rate: float) -> int:
    return max(1, int(round(control_rate / rate)))


def simulate(
    scenario: Scenario,
    out_dir: Path | None = None,
    keep_arrays: bool = True,
    progress: Callable[[float, float], None] | None = None,
    extra_summary: dict[str, Any] | None = None,
    gui: Any = None,
) -> Results:
    """Run a scenario to its duration (or until interrupted) and return its results."""
    import pybullet as p

    from fctl.sim import build
    from fctl.sim.dynamics import KinematicDynamics, PhysicsDynamics

    scenario.validate()
    wall_start = time.perf_counter()
    sc = scenario
    profile: Any = sc.robot
    n = sc.team.size
    targets = np.array(sc.team.targets, dtype=np.int64)
    followers = targets >= 0
    tgt = np.where(followers, targets, 0)
    dt = 1.0 / sc.timing.control_rate
    ticks = int(round(sc.duration / dt))

    seeds = np.random.SeedSequence(sc.seed).spawn(2)
    rng_neighbour = np.random.default_rng(seeds[0])
    rng_obstacle = np.random.default_rng(seeds[1])

    kinematic = sc.dynamics == "kinematic"
    # Physics steps must tile the control period exactly: the physics rate is raised to the
    # nearest whole multiple of the control rate (240 Hz under a 50 Hz controller: 250 Hz).
    substeps = max(1, math.ceil(sc.timing.physics_rate / sc.timing.control_rate - 1e-9))
    connect = gui.connect if gui is not None else build.connect
    client = connect(dt / substeps, sc.timing.solver_iterations)
    writer: RunWriter | None = None
    try:
        poses = np.array(sc.team.poses, dtype=float)
        scene = build.build_scene(client, sc.world, profile, poses, kinematic=kinematic)
        robot_uids = np.array(scene.robots, dtype=np.int64)
        dynamics: Any = (
            KinematicDynamics(scene, dt)
            if kinematic
            else PhysicsDynamics(scene, profile, substeps)
        )
        if not kinematic:
            poses = build.read_poses(scene)
        # Ray tests see a body only once its bounding box is in the broadphase; before the first
        # physics step that needs an explicit pass, or the first sample would miss every robot.
        p.performCollisionDetection(physicsClientId=client)

        height = float(profile.sensor_height)
        neighbour = NeighbourSensorModel(sc.neighbour, targets, float(profile.radius), height, rng_neighbour)
        obstacle = ObstacleSensorModel(sc.obstacle, n, float(profile.radius), height, rng_obstacle)
        runner = AutomatonRunner(sc.automaton, sc.team.targets, dt, sc.team.setpoints)
        has = runner.params.has
        safety = SafetyMonitor(sc.world, float(profile.radius), n)
        leader_state = LeaderState()
        waypoint_total = len(sc.reference.points) if isinstance(sc.reference, WaypointReference) else 0

        every_nb = _every(sc.timing.control_rate, sc.neighbour.rate)
        every_ob = _every(sc.timing.control_rate, sc.obstacle.rate)
        every_log = _every(sc.timing.control_rate, sc.timing.log_rate)
        every_check = _every(sc.timing.control_rate, sc.timing.check_rate)
        comm_lag = int(round(sc.neighbour.comm_delay / dt))
        # Commands the targets broadcast: index 0 is the latest applied command.
        sent: deque[tuple[FloatArray, FloatArray]] = deque(maxlen=comm_lag + 1)
        v_applied = np.zeros(n)
        w_applied = np.zeros(n)
        sent.append((v_applied, w_applied))

        if out_dir is not None:
            writer = RunWriter(out_dir, runner.names, sc.team.targets)
        recorder = _Recorder(keep_arrays)
        events: list[dict[str, Any]] = []

        def emit(record: dict[str, Any]) -> None:
            if writer is not None:
                writer.event(record)
            if keep_arrays:
                events.append(record)

        lost_before = np.zeros(n, dtype=bool)
        singular_before = np.zeros(n, dtype=bool)
        parked_before = np.zeros(n, dtype=bool)
        parked_since = np.zeros(n)
        mode_time = np.zeros((n, len(runner.names)))
        switch_count = np.zeros(n, dtype=np.int64)
        lost_count = 0
        ticks_done = 0
        complete = False
        interrupted = False
        try:
            for k in range(ticks + 1):
                t = k * dt
                # -- sense: every ray of this tick in one batch --------------------------------
                cast_nb = k % every_nb == 0
                cast_ob = sc.obstacle.enabled and k % every_ob == 0
                starts, ends = [], []
                if cast_ob:
                    s, e = obstacle.rays(poses)
                    starts.append(s)
                    ends.append(e)
                los = cast_nb and neighbour.ray_count > 0
                if los:
                    s, e = neighbour.rays(poses)
                    starts.append(s)
                    ends.append(e)
                los_uid = None
                if starts:
                    hits = rays.cast(client, np.concatenate(starts), np.concatenate(ends))
                    m = obstacle.ray_count if cast_ob else 0
                    if cast_ob:
                        obstacle.update(t, hits.uid[:m], hits.fraction[:m], robot_uids)
                    if los:
                        los_uid = hits.uid[m:]
                if cast_nb:
                    neighbour.update(t, poses, los_uid, robot_uids)
                nb = neighbour.reading
                ob = obstacle.reading

                newly_lost = nb.lost & ~lost_before
                for i in np.flatnonzero(newly_lost):
                    emit({"t": t, "robot": int(i) + 1, "kind": "target_lost", "target": int(targets[i]) + 1})
                for i in np.flatnonzero(lost_before & ~nb.lost):
                    emit({"t": t, "robot": int(i) + 1, "kind": "target_found", "target": int(targets[i]) + 1})
                lost_count += int(newly_lost.sum())
                lost_before = nb.lost.copy()

                # -- automaton -------------------------------------------------------------------
                params = runner.parameter_values(t)
                d0, beta0 = set_point(params, {b: h[runner.mode] for b, h in has.items()})
                ex, ey = body_frame_error(nb.d, nb.beta, d0, beta0)
                err = np.where(followers, np.hypot(ex, ey), 0.0)
                obs = Observation(
                    t=t,
                    obstacle=ob.nearest,
                    lost=nb.lost,
                    position_error=err,
                    waypoints_reached=leader_state.reached,
                    waypoint_total=waypoint_total,
                    d=nb.d,
                    beta=nb.beta,
                    gamma=nb.gamma,
                )
                switches, zeno = runner.step(obs)
                for sw in switches:
                    switch_count[sw.robot] += 1
                    emit(
                        {
                            "t": t,
                            "robot": sw.robot + 1,
                            "kind": "transition",
                            "from": sw.source,
                            "to": sw.target,
                            "guard": sw.guard,
                            "values": sw.values,
                        }
                    )
                for z in zeno:
                    emit({"t": t, "robot": z + 1, "kind": "zeno", "window": sc.automaton.zeno_window})
                if switches:
                    params = runner.parameter_values(t)
                mode_now = runner.mode
                has_now = {b: h[mode_now] for b, h in has.items()}
                d0, beta0 = set_point(params, has_now)
                slots_now = slot_masks(has_now, n)

                # -- control ---------------------------------------------------------------------
                v_sent, w_sent = sent[-1]  # comm_lag ticks older than the latest (maxlen comm_lag + 1)
                inputs = LawInputs(
                    t=t,
                    dt=dt,
                    d=nb.d,
                    beta=nb.beta,
                    gamma=nb.gamma,
                    lost=nb.lost,
                    v_target=v_sent[tgt],
                    omega_target=w_sent[tgt],
                    alpha=ob.alpha,
                    contour_seen=ob.seen,
                    obstacle_ranges=ob.ranges,
                    obstacle_hit=ob.hit,
                    ray_angles=obstacle.angles,
                )
                v_cmd, w_cmd, singular = blended_command(inputs, params, has_now)
                # A follower that never saw its target has no estimate to act on.
                blind = followers & ~nb.ever_seen
                if sc.neighbour.lost_policy == "stop":
                    halt = followers & (nb.lost | blind)
                    v_cmd = np.where(halt, 0.0, v_cmd)
                    w_cmd = np.where(halt, 0.0, w_cmd)
                else:
                    v_cmd = np.where(nb.lost, v_cmd * sc.neighbour.lost_speed_factor, v_cmd)
                    w_cmd = np.where(nb.lost, w_cmd * sc.neighbour.lost_speed_factor, w_cmd)
                    v_cmd = np.where(blind, 0.0, v_cmd)
                    w_cmd = np.where(blind, 0.0, w_cmd)
                singular &= followers & ~blind
                # Parallel tracking cannot hold a formation behind a target that stands still
                # (the paper's remark after Theorem 1): report it once the target has been parked
                # for PARKED_AFTER seconds (not at once: every robot starts at rest).
                still = (np.abs(v_sent[tgt]) < 1e-9) & (np.abs(w_sent[tgt]) < 1e-9)
                parked_since = np.where(still, parked_since, t)
                parked = followers & slots_now["parallel"] & (t - parked_since >= PARKED_AFTER)
                for i in np.flatnonzero(parked & ~parked_before):
                    emit({"t": t, "robot": int(i) + 1, "kind": "numeric", "detail": "parallel tracking behind a target at rest: a parallel formation cannot be stabilised without target motion"})
                parked_before = parked
                for i in np.flatnonzero(singular & ~singular_before):
                    emit({"t": t, "robot": int(i) + 1, "kind": "numeric", "detail": "serial tracking near its singular set (d -> 0 or |beta| -> pi/2); commands saturated"})
                singular_before = singular

                v_ref, w_ref, reached = reference_command(sc.reference, t, tuple(poses[0]), leader_state)
                if reached:
                    emit({"t": t, "robot": 1, "kind": "waypoint", "index": leader_state.reached - 1})
                if sc.leader_avoids and slots_now["avoid"][0] and ob.seen[0]:
                    # The leader's reference plays its tracking terms: it gets the avoidance
                    # weight eq. (12) gives its mode, and the reference the rest.
                    w = blend_weights(
                        params["alpha_s"][:1],
                        params["beta_a"][:1],
                        slots_now["avoid"][:1],
                        slots_now["serial"][:1],
                        slots_now["parallel"][:1],
                        ob.seen[:1],
                    )
                    w_avoid = float(w.avoid[0])
                    avoid_name = next(b for b, h in has_now.items() if h[0] and get_law(b).slot == "avoid")
                    v_oa, w_oa, _ = get_law(avoid_name).evaluate(inputs, law_values(avoid_name, params))
                    v_ref = w_avoid * float(v_oa[0]) + (1 - w_avoid) * v_ref
                    w_ref = w_avoid * float(w_oa[0]) + (1 - w_avoid) * w_ref
                v_cmd[0], w_cmd[0] = v_ref, w_ref

                v_applied, w_applied = saturate(
                    v_cmd,
                    w_cmd,
                    v_applied,
                    w_applied,
                    dt,
                    profile.v_max,
                    profile.omega_max,
                    profile.wheel_speed_max,
                    profile.wheel_radius,
                    profile.track_width,
                    profile.accel_max,
                    profile.alpha_max,
                )
                sent.appendleft((v_applied, w_applied))

                # -- record ----------------------------------------------------------------------
                log_now = writer is not None and (k % every_log == 0 or k == ticks)
                if log_now or keep_arrays:
                    d_true, b_true, g_true = relative_state(poses, targets)
                if k % every_check == 0 or k == ticks:
                    safety.check(t, poses, emit)
                mode_time[np.arange(n), mode_now] += dt if k < ticks else 0.0
                if log_now:
                    assert writer is not None
                    cols = {
                        "x": poses[:, 0],
                        "y": poses[:, 1],
                        "theta": poses[:, 2],
                        "v": v_applied,
                        "omega": w_applied,
                        "d": d_true,
                        "beta": b_true,
                        "gamma": g_true,
                        "d_meas": np.where(followers, nb.d, 0.0),
                        "beta_meas": np.where(followers, nb.beta, 0.0),
                        "lost": nb.lost.astype(np.int64),
                        "d0": np.where(followers, d0, 0.0),
                        "beta0": np.where(followers, beta0, 0.0),
                        "obstacle": np.where(np.isfinite(ob.nearest), ob.nearest, sc.obstacle.range),
                    }
                    writer.rows(t, cols, mode_now)
                if keep_arrays:
                    recorder.add(
                        t=np.array(t),
                        poses=poses,
                        v=v_applied,
                        omega=w_applied,
                        d=d_true,
                        beta=b_true,
                        gamma=g_true,
                        d_meas=nb.d,
                        beta_meas=nb.beta,
                        gamma_meas=nb.gamma,
                        lost=nb.lost,
                        mode=mode_now,
                        d0=d0,
                        beta0=beta0,
                    )
                ticks_done = k
                if progress is not None:
                    progress(t, sc.duration)
                if gui is not None:
                    gui(t, poses, runner.mode_names())
                if k < ticks:
                    poses = dynamics.advance(poses, v_applied, w_applied)
            complete = True
        except KeyboardInterrupt:
            interrupted = True

        # -- summary -----------------------------------------------------------------------------
        d_true, b_true, g_true = relative_state(poses, targets)
        ex, ey = body_frame_error(d_true, b_true, d0, beta0)
        final_errors = {
            str(i + 1): {
                "d": float(d_true[i] - d0[i]),
                "beta": float(b_true[i] - beta0[i]),
                "gamma": float(g_true[i]),
                "position": float(math.hypot(ex[i], ey[i])),
            }
            for i in np.flatnonzero(followers)
        }
        summary: dict[str, Any] = {
            "complete": complete,
            "name": sc.name,
            "robots": n,
            "seed": sc.seed,
            "dynamics": sc.dynamics,
            "duration": sc.duration,
            "simulated_time": ticks_done * dt,
            "ticks": ticks_done + 1,
            "control_rate": sc.timing.control_rate,
            "collisions": safety.collisions,
            "min_robot_distance": safety.min_robot_distance,
            "min_obstacle_distance": safety.min_obstacle_distance,
            "lost_count": lost_count,
            "final_errors": final_errors,
            "mode_time": {
                str(i + 1): {runner.names[m]: float(mode_time[i, m]) for m in range(len(runner.names)) if mode_time[i, m] > 0}
                for i in range(n)
            },
            "switches": {str(i + 1): int(switch_count[i]) for i in range(n)},
            "wall_time": time.perf_counter() - wall_start,
        }
        if extra_summary:
            summary.update(extra_summary)
        if writer is not None:
            writer.finish(summary, scene_description(sc, runner.names))
            writer = None
    finally:
        if writer is not None:
            writer.close()
        if p.isConnected(physicsClientId=client):
            p.disconnect(physicsClientId=client)

    results = Results(
        t=recorder.stacked("t", ()),
        poses=recorder.stacked("poses", (n, 3)),
        v=recorder.stacked("v", (n,)),
        omega=recorder.stacked("omega", (n,)),
        d=recorder.stacked("d", (n,)),
        beta=recorder.stacked("beta", (n,)),
        gamma=recorder.stacked("gamma", (n,)),
        d_meas=recorder.stacked("d_meas", (n,)),
        beta_meas=recorder.stacked("beta_meas", (n,)),
        gamma_meas=recorder.stacked("gamma_meas", (n,)),
        lost=recorder.stacked("lost", (n,), bool),
        mode=recorder.stacked("mode", (n,), np.int64),
        d0=recorder.stacked("d0", (n,)),
        beta0=recorder.stacked("beta0", (n,)),
        mode_names=list(runner.names),
        targets=sc.team.targets,
        summary=summary,
        events=events,
    )
    if interrupted:
        raise Interrupted("the run was interrupted; partial outputs are marked complete: false")
    return results


def scene_description(sc: Scenario, mode_names: list[str]) -> dict[str, Any]:
    """What plots and renders need to redraw a run (scene.json)."""
    from dataclasses import asdict

    return {
        "name": sc.name,
        "world": sc.world.to_dict(),  # type: ignore[attr-defined]
        "robot": sc.robot.to_dict(),  # type: ignore[attr-defined]
        "targets": [t + 1 if t >= 0 else 0 for t in sc.team.targets],
        "modes": mode_names,
        "dynamics": sc.dynamics,
        "sensors": {"neighbour": asdict(sc.neighbour), "obstacle": asdict(sc.obstacle)},
        "duration": sc.duration,
    }
