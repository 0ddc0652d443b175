"""fctl's per-tick overhead against a raw PyBullet loop doing the same PyBullet work.

    python bench/overhead.py [--robots 4,32,128,512,1000] [--modes kinematic,physics]
                             [--physics-max 512] [--repeats 3] [--memory] [--profile 4,512]

The scene: a grid of ``columns`` robots per row, 0.8 m apart (columns of 10 for 1000 robots, as in
../shared/perf/NOTES.md), the diffdrive profile, an empty world with a ground plane and a few
boxes along both flanks (one per 20 robots, at least 4); obstacle sensors on (16 rays over 180
degrees, 1.5 m, 20 Hz), neighbour line-of-sight rays on (one per follower, 20 Hz), 20 Hz control,
physics at the engine's defaults (``fctl.scenario.spec.Timing``: 120 Hz, 6 substeps per tick, 20
solver iterations since issue 12; 240 Hz, 12 substeps and 10 iterations before). Every column is a serial chain behind its head; the heads
form a serial chain along the first row, each column staggered 0.4 m behind the previous one so
that no head starts on the serial law's singular set. fctl runs with ``keep_arrays=False`` and no
run directory, so the timing is the tick loop alone.

The raw loop is plain PyBullet and numpy, no fctl code: the same URDFs loaded with the same flags
into the same world, and per tick exactly the PyBullet calls fctl makes, on exactly the same
poses: it replays fctl's own trajectory (recorded beforehand), so both cast the same rays at the
same bodies. Kinematic: one rayTestBatch (split at 16000 rays, PyBullet's limit, like fctl) and
resetBasePositionAndOrientation per robot. Physics: one rayTestBatch, getBasePositionAndOrientation
per robot, setJointMotorControlArray per robot (the wheel speeds of fctl's recorded commands) and
one stepSimulation call per substep. Only the loop is timed in both (per-tick timestamps; scene building and
URDF loading excluded). fctl and raw runs alternate back to back; medians of ``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import math
import pstats
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p

from fctl.scenario.spec import Timing

ROOT = Path(__file__).resolve().parent.parent
CONTROL_RATE = 20.0
# The engine's defaults, so that both loops run what a mission without `rates physics=` runs.
PHYSICS_RATE = Timing.physics_rate
SOLVER_ITERATIONS = Timing.solver_iterations
SPACING = 0.8
RAYS, FOV, RANGE = 16, math.pi, 1.5
RAY_MARGIN = 0.005  # fctl starts rays this far outside the robot's footprint
MAX_BATCH = 16000
TICKS = {4: 400, 32: 200, 128: 100, 512: 40, 1000: 30}


def _stamp() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def _per_tick(stamps: list[tuple[float, float]]) -> tuple[float, float]:
    """(wall, CPU) ms per tick between the first and the last stamp."""
    ticks = len(stamps) - 1
    return (
        1e3 * (stamps[-1][0] - stamps[0][0]) / ticks,
        1e3 * (stamps[-1][1] - stamps[0][1]) / ticks,
    )


# ---- the scenario, for fctl -------------------------------------------------------------------


def layout(n: int) -> tuple[list[tuple[float, float, float]], list[int], int]:
    """Start poses, formation graph and column count of the benchmark grid."""
    columns = 10 if n >= 1000 else max(1, math.ceil(math.sqrt(n)))
    poses, targets = [], []
    for i in range(n):
        row, col = i // columns, i % columns
        poses.append((-SPACING * row - 0.4 * col, -SPACING * col, 0.0))
        targets.append(-1 if i == 0 else (i - columns if row > 0 else i - 1))
    return poses, targets, columns


def boxes(n: int, poses: list[tuple[float, float, float]]) -> list[tuple[float, float]]:
    """Box centres along both flanks of the grid, 1 m outside it, in reach of the outer columns."""
    per_side = max(2, n // 40)
    xy = np.array([q[:2] for q in poses])
    xs = np.linspace(xy[:, 0].min() - 1.0, xy[:, 0].max() + 3.0, per_side)
    top, bottom = xy[:, 1].max() + 1.0, xy[:, 1].min() - 1.0
    return [(float(x), float(y)) for y in (top, bottom) for x in xs]


def scenario(n: int, dynamics: str, ticks: int) -> Any:
    from fctl.automaton.model import Mode, Term, single_mode
    from fctl.scenario.spec import (
        ConstantReference,
        NeighbourSensor,
        ObstacleSensor,
        Scenario,
        Team,
        Timing,
    )
    from fctl.scenario.world import Box, World
    from fctl.sim import named_profile

    poses, targets, _ = layout(n)
    world = World(
        name="bench", boxes=tuple(Box(center=c, size=(0.3, 0.3, 0.5)) for c in boxes(n, poses))
    )
    serial = Term("serial", (("d0", SPACING), ("beta0", 0.0), ("k", 0.5)))
    return Scenario(
        world=world,
        robot=named_profile("diffdrive"),
        team=Team(poses=tuple(poses), targets=tuple(targets)),
        reference=ConstantReference(0.2, 0.0),
        automaton=single_mode(Mode("follow", (serial,))),
        neighbour=NeighbourSensor(rate=CONTROL_RATE, line_of_sight=True),
        obstacle=ObstacleSensor(rays=RAYS, fov=FOV, range=RANGE, rate=CONTROL_RATE),
        duration=ticks / CONTROL_RATE,
        dynamics=dynamics,  # type: ignore[arg-type]
        timing=Timing(control_rate=CONTROL_RATE, physics_rate=PHYSICS_RATE, log_rate=CONTROL_RATE),
    )


def time_fctl(
    sc: Any, keep: bool = False, out_dir: Path | None = None
) -> tuple[tuple[float, float], Any]:
    """(wall, CPU) ms per tick of fctl's loop (first to last tick, setup excluded), and the
    results."""
    from fctl.sim.loop import simulate

    stamps: list[tuple[float, float]] = []
    r = simulate(
        sc, out_dir=out_dir, keep_arrays=keep, progress=lambda t, d: stamps.append(_stamp())
    )
    return _per_tick(stamps), r


# ---- the raw loop: plain PyBullet, no fctl code ----------------------------------------------


class RawScene:
    """The benchmark scene built with plain PyBullet calls (what fctl.sim.build does)."""

    def __init__(self, sc: Any, kinematic: bool) -> None:
        prof = sc.robot
        self.kinematic = kinematic
        self.c = p.connect(p.DIRECT)
        c = self.c
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setPhysicsEngineParameter(
            fixedTimeStep=1.0 / PHYSICS_RATE,
            numSolverIterations=SOLVER_ITERATIONS,
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )
        ground = p.createMultiBody(
            0.0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c), physicsClientId=c
        )
        p.changeDynamics(
            ground,
            -1,
            lateralFriction=1.0,
            rollingFriction=0.0,
            spinningFriction=0.0,
            physicsClientId=c,
        )
        shape = p.createCollisionShape(
            p.GEOM_BOX, halfExtents=(0.15, 0.15, 0.25), physicsClientId=c
        )
        for b in sc.world.boxes:
            p.createMultiBody(
                0.0, shape, basePosition=(b.center[0], b.center[1], 0.25), physicsClientId=c
            )
        flags = (
            p.URDF_USE_INERTIA_FROM_FILE
            | p.URDF_USE_IMPLICIT_CYLINDER
            | p.URDF_ENABLE_CACHED_GRAPHICS_SHAPES
        )
        urdf = str(prof.kinematic_urdf if kinematic else prof.urdf)
        self.z = prof.wheel_radius
        self.uids = []
        for x, y, th in sc.team.poses:
            self.uids.append(
                p.loadURDF(
                    urdf,
                    (x, y, self.z),
                    (0, 0, math.sin(th / 2), math.cos(th / 2)),
                    useFixedBase=kinematic,
                    flags=flags,
                    physicsClientId=c,
                )
            )
        info = p.getDynamicsInfo(self.uids[0], -1, physicsClientId=c)
        self.com = np.array(info[3])  # base frame -> centre of mass offset (kinematic URDF: 0)
        if not kinematic:
            names = {
                p.getJointInfo(self.uids[0], j, physicsClientId=c)[1].decode(): j
                for j in range(p.getNumJoints(self.uids[0], physicsClientId=c))
            }
            self.joints = [names[prof.left_wheel_joint], names[prof.right_wheel_joint]]
            for u in self.uids:
                for link in range(-1, p.getNumJoints(u, physicsClientId=c)):
                    p.changeDynamics(
                        u, link, linearDamping=0.0, angularDamping=0.0, physicsClientId=c
                    )
                p.setJointMotorControlArray(
                    u,
                    self.joints,
                    p.VELOCITY_CONTROL,
                    targetVelocities=[0, 0],
                    forces=[0, 0],
                    physicsClientId=c,
                )
        p.performCollisionDetection(physicsClientId=c)
        self.radius = prof.radius
        self.height = prof.sensor_height
        self.torque = prof.wheel_torque_max
        self.targets = np.array(sc.team.targets)
        self.follow = np.flatnonzero(self.targets >= 0)
        self.angles = np.linspace(-FOV / 2, FOV / 2, RAYS)

    def rays(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Obstacle fans and line-of-sight rays of one tick, as float64 arrays (PyBullet built
        with numpy reads them without lists, as fctl.sim.rays passes them)."""
        n = len(poses)
        a = poses[:, 2:3] + self.angles
        cs, sn = np.cos(a), np.sin(a)
        off = self.radius + RAY_MARGIN
        start = np.empty((n * RAYS + len(self.follow), 3))
        end = np.empty_like(start)
        m = n * RAYS
        start[:m, 0] = (poses[:, 0:1] + off * cs).ravel()
        start[:m, 1] = (poses[:, 1:2] + off * sn).ravel()
        end[:m, 0] = (poses[:, 0:1] + RANGE * cs).ravel()
        end[:m, 1] = (poses[:, 1:2] + RANGE * sn).ravel()
        f, j = self.follow, self.targets[self.follow]
        delta = poses[j, :2] - poses[f, :2]
        dist = np.maximum(np.hypot(delta[:, 0], delta[:, 1]), 1e-9)
        start[m:, :2] = poses[f, :2] + delta / dist[:, None] * np.minimum(off, 0.5 * dist)[:, None]
        end[m:, :2] = poses[j, :2]
        start[:, 2] = end[:, 2] = self.height
        return start, end

    def cast(self, poses: np.ndarray) -> None:
        s, e = self.rays(poses)
        for lo in range(0, len(s), MAX_BATCH):
            p.rayTestBatch(s[lo : lo + MAX_BATCH], e[lo : lo + MAX_BATCH], physicsClientId=self.c)

    def close(self) -> None:
        p.disconnect(physicsClientId=self.c)


def time_raw_kinematic(sc: Any, trajectory: np.ndarray) -> tuple[float, float]:
    raw = RawScene(sc, kinematic=True)
    try:
        stamps = []
        for k in range(len(trajectory)):
            raw.cast(trajectory[k])
            stamps.append(_stamp())
            if k + 1 < len(trajectory):
                nxt = trajectory[k + 1]
                half = 0.5 * nxt[:, 2]
                pos = np.column_stack([nxt[:, 0], nxt[:, 1], np.full(len(nxt), raw.z)]).tolist()
                orn = np.column_stack(
                    [np.zeros_like(half), np.zeros_like(half), np.sin(half), np.cos(half)]
                ).tolist()
                for u, ps, q in zip(raw.uids, pos, orn, strict=True):
                    p.resetBasePositionAndOrientation(u, ps, q, physicsClientId=raw.c)
        return _per_tick(stamps)
    finally:
        raw.close()


def time_raw_physics(
    sc: Any, v: np.ndarray, omega: np.ndarray, seen: list | None = None
) -> tuple[float, float]:
    """ms per tick of the raw physics loop; ``seen`` collects the poses it read (for checks)."""
    raw = RawScene(sc, kinematic=False)
    prof = sc.robot
    substeps = int(round(PHYSICS_RATE / CONTROL_RATE))
    left = (v - 0.5 * prof.track_width * omega) / prof.wheel_radius
    right = (v + 0.5 * prof.track_width * omega) / prof.wheel_radius
    try:
        stamps = []
        n = len(raw.uids)
        pos, quat = np.empty((n, 3)), np.empty((n, 4))
        for k in range(len(v)):
            for i, u in enumerate(raw.uids):
                a, b = p.getBasePositionAndOrientation(u, physicsClientId=raw.c)
                pos[i], quat[i] = a, b
            x, y, z, w = quat.T
            yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
            c, s = np.cos(yaw), np.sin(yaw)  # base frame = centre of mass - R(yaw) com offset
            poses = np.column_stack(
                [
                    pos[:, 0] - c * raw.com[0] + s * raw.com[1],
                    pos[:, 1] - s * raw.com[0] - c * raw.com[1],
                    yaw,
                ]
            )
            raw.cast(poses)
            stamps.append(_stamp())
            if seen is not None:
                seen.append(poses)
            if k + 1 < len(v):
                for u, wl, wr in zip(raw.uids, left[k].tolist(), right[k].tolist(), strict=True):
                    p.setJointMotorControlArray(
                        u,
                        raw.joints,
                        p.VELOCITY_CONTROL,
                        targetVelocities=[wl, wr],
                        forces=[raw.torque, raw.torque],
                        physicsClientId=raw.c,
                    )
                for _ in range(substeps):
                    p.stepSimulation(physicsClientId=raw.c)
        return _per_tick(stamps)
    finally:
        raw.close()


# ---- the measurements -------------------------------------------------------------------------


def overhead_table(
    robots: list[int], modes: list[str], physics_max: int, repeats: int, kernels: list[str]
) -> None:
    from fctl import fast

    print("ms per tick, medians of the runs; 'pairs' is the median of the ratios of the fctl/raw")
    print(
        "pairs run back to back. CPU = this process's CPU time (robust to other load), wall = elapsed."
    )
    print("kernel: fctl's tick path (fctl.fast: numpy, or the numba twins; the same trajectory)")
    print(
        f"{'N':>5} | {'mode':9} | {'kernel':6} | {'ticks':>5} | {'raw CPU':>8} | {'fctl CPU':>8} | {'ratio':>5} | {'pairs':>5}"
        f" | {'raw wall':>8} | {'fctl wall':>9} | {'ratio':>5}"
    )
    for mode in modes:
        for n in robots:
            if mode == "physics" and n > physics_max:
                print(f"{n:>5} | {mode:9} | skipped (--physics-max {physics_max})")
                continue
            ticks = TICKS.get(n, max(20, 4000 // n))
            sc = scenario(n, mode, ticks)
            _, rec = time_fctl(sc, keep=True)  # the trajectory the raw loop replays (and a warm-up)
            for kernel in kernels[1:]:  # the twins compute the same run, bit for bit
                with fast.using(kernel):
                    other = time_fctl(sc, keep=True)[1]
                if not np.array_equal(other.poses, rec.poses):
                    raise SystemExit(f"{kernel} and {kernels[0]} trajectories differ at N={n} {mode}")
            by_kernel: dict[str, list] = {k: [] for k in kernels}
            raw_ms = []
            for _ in range(repeats):
                for kernel in kernels:
                    with fast.using(kernel):
                        by_kernel[kernel].append(time_fctl(sc)[0])
                if mode == "kinematic":
                    raw_ms.append(time_raw_kinematic(sc, rec.poses))
                else:
                    seen: list = []
                    raw_ms.append(time_raw_physics(sc, rec.v, rec.omega, seen))
                    # Same scene, same wheel commands: the raw loop reproduces fctl's trajectory.
                    drift = float(np.abs(np.array(seen)[:, :, :2] - rec.poses[:, :, :2]).max())
                    if drift > 1e-4:
                        print(f"warning: raw physics replay drifted {drift:.2e} m from fctl's run")
            rw, rc = (statistics.median(x[i] for x in raw_ms) for i in (0, 1))
            for kernel, fctl_ms in by_kernel.items():
                fw, fc = (statistics.median(x[i] for x in fctl_ms) for i in (0, 1))
                pairs = statistics.median(f[1] / r[1] for f, r in zip(fctl_ms, raw_ms, strict=True))
                print(
                    f"{n:>5} | {mode:9} | {kernel:6} | {ticks:>5} | {rc:>8.3f} | {fc:>8.3f} | {fc / rc:>5.2f} | {pairs:>5.2f}"
                    f" | {rw:>8.3f} | {fw:>9.3f} | {fw / rw:>5.2f}",
                    flush=True,
                )


def _status_mb(key: str) -> float:
    """A memory figure of this process from /proc/self/status (Linux), in MB. VmHWM is the peak
    resident set of this process image; ru_maxrss is not usable here, as Linux carries it over
    from the parent across fork and exec."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) / 1024.0
    raise KeyError(key)


def memory_child(n: int, ticks: int, mode: str) -> None:
    """Run once in this process and print RSS before the run, peak RSS, and wall ms per tick."""
    import tempfile

    sc = scenario(n, "kinematic", ticks)
    before = _status_mb("VmRSS")
    if mode == "rundir":
        with tempfile.TemporaryDirectory() as tmp:
            ms, _ = time_fctl(sc, out_dir=Path(tmp) / "run")
    else:
        ms, _ = time_fctl(sc, keep=(mode == "arrays"))
    print(f"{before:.1f} {_status_mb('VmHWM'):.1f} {ms[0]:.2f}")


def memory_table(n: int, short: int, long: int) -> None:
    print(
        f"\nmemory of one {n}-robot kinematic run per fresh process (VmHWM), {short} vs {long} ticks"
    )
    print(
        "none: keep_arrays=False; rundir: + run directory, log_rate 20 Hz; arrays: keep_arrays=True"
    )
    print(
        f"{'keep':8} | {'ticks':>5} | {'RSS before run MB':>17} | {'peak RSS MB':>11} | {'wall ms/tick':>12}"
    )
    for mode in ("none", "rundir", "arrays"):
        for ticks in (short, long):
            out = subprocess.run(
                [sys.executable, __file__, "--memory-child", f"{n},{ticks},{mode}"],
                capture_output=True,
                text=True,
                check=True,
                cwd=ROOT,
            ).stdout.split()
            print(
                f"{mode:8} | {ticks:>5} | {float(out[0]):>17.1f} | {float(out[1]):>11.1f} | {float(out[2]):>12.1f}",
                flush=True,
            )


def profile(n: int, ticks: int, top: int = 25) -> None:
    """cProfile of fctl's tick loop alone (from the first tick's end to the last one's; scene
    building and set-up excluded), kinematic: each function's own time in us per tick."""
    from fctl.sim.loop import simulate

    sc = scenario(n, "kinematic", ticks)
    time_fctl(sc)  # warm-up
    prof = cProfile.Profile()
    count = [0]

    def tick(t: float, duration: float) -> None:
        count[0] += 1
        if count[0] == 1:
            prof.enable()
        elif count[0] == ticks + 1:
            prof.disable()

    simulate(sc, keep_arrays=False, progress=tick)
    stats = pstats.Stats(prof, stream=io.StringIO())
    rows = []
    total = 0.0
    for (file, line, func), (_, ncalls, tottime, cumtime, _) in stats.stats.items():  # type: ignore[attr-defined]
        total += tottime
        where = f"{Path(file).name}:{line}" if file != "~" else "(C)"
        rows.append((tottime, cumtime, ncalls, f"{where} {func}"))
    rows.sort(reverse=True)
    per = 1e6 / ticks
    print(
        f"\nprofile, N={n} kinematic, {ticks} ticks (cProfile adds its own cost per call); own time:"
    )
    print(f"{'us/tick':>9} | {'cum us/tick':>11} | {'calls/tick':>10} | function")
    for tottime, cumtime, ncalls, name in rows[:top]:
        print(f"{per * tottime:>9.1f} | {per * cumtime:>11.1f} | {ncalls / ticks:>10.1f} | {name}")
    print(f"{per * total:>9.1f} | total per tick under the profiler")


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--robots", default="4,32,128,512,1000")
    ap.add_argument("--modes", default="kinematic,physics")
    ap.add_argument("--physics-max", type=int, default=512)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--memory", action="store_true", help="peak RSS, 1000 robots, short vs long run"
    )
    ap.add_argument("--memory-ticks", default="100,1000")
    ap.add_argument("--profile", default="", help="robot counts to profile, e.g. 4,512")
    ap.add_argument(
        "--kernels",
        default="",
        help="fctl tick paths to time, e.g. numpy,numba (default: numpy, and numba where installed); "
        "the profile runs the last",
    )
    ap.add_argument("--no-table", action="store_true")
    ap.add_argument("--memory-child", default="", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.memory_child:
        n, ticks, mode = a.memory_child.split(",")
        memory_child(int(n), int(ticks), mode)
        return
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, {p.__file__.split('/')[-1]}")
    from fctl import fast

    kernels = [k for k in a.kernels.split(",") if k] or ["numpy"] + (["numba"] if fast._load() else [])
    if not a.no_table:
        overhead_table(
            [int(x) for x in a.robots.split(",")], a.modes.split(","), a.physics_max, a.repeats, kernels
        )
    if a.memory:
        short, long = (int(x) for x in a.memory_ticks.split(","))
        memory_table(1000, short, long)
    for n in [int(x) for x in a.profile.split(",") if x]:
        with fast.using(kernels[-1]):
            print(f"\nkernel: {fast.describe()}")
            profile(n, TICKS.get(n, 100) if n > 4 else 1000)


if __name__ == "__main__":
    main()
