"""fctl's learning environments against VMAS, side by side in one run: env-steps/s and
simulated seconds per wall second at M environments.

    python bench/env_throughput.py [--envs 1,16,64,256] [--repeats 3] [--vmas-python PY] [--simulators pybullet,native]
                                   [--mission missions/paper/fig5_serial.mission] [--no-fan]
                                   [--jsonl FILE] [--markdown FILE]

bench/vmas_side_by_side.sh sets VMAS up in a virtual environment of its own and calls this.

fctl: the mission (default fig5, 4 robots) in kinematic integration with the 16-ray obstacle
fan on (the mission setting ``obstacle.enabled=on``: 16 rays over 180 degrees, 1.5 m, at the
control rate; its ranges are in the observation, ``EnvConfig.obstacle_ranges``), 20 Hz, so a
step is 0.05 s, in each world of ``--simulators`` (PyBullet: one client per scene, each member
writing its own poses before it casts; native: one compiled cast for every member of a stacked step, ``Native2DBackend.cast_stack``). "M environments" is ``fctl.envs.vector.FormationVectorEnv`` with ``num_envs=M``
where that module imports, else ``FormationParallelEnv`` M times stepped in a Python loop (each
with its own PyBullet client); the output says which. An environment whose episode ends is reset
in the timed loop (what a vector env's autoreset does).

VMAS: ``../shared/perf/vmas/bench_vmas.py`` (run by path, in VMAS's python) on ``navigation``
(4 agents, a 12-ray lidar each, dt 0.1 s), one torch thread, and fctl's native cast on as many
threads as VMAS's torch (``--vmas-threads``, default 1; ``FCTL_CAST_THREADS``, fctl.world2d.threads):
the rest of both steps is one thread.

Both draw random actions inside the timed loop (VMAS with its ``get_random_action``, fctl with
one numpy draw for every environment), after ``--warm`` untimed steps; environments are built
before the clock starts. Every repeat measures VMAS then fctl at each M in turn, so the
machine's drift hits both. The table gives the median over repeats and [min, max]; the ratio
column is the median of each repeat's fctl / VMAS.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
VMAS_SCRIPT = ROOT.parent / "shared" / "perf" / "vmas" / "bench_vmas.py"
FAN_ON = {"dynamics": "kinematic", "obstacle.enabled": "on"}


@dataclass(frozen=True)
class Sample:
    """One timed measurement of one simulator at one M."""

    sim: str  # "fctl" or "vmas"
    envs: int
    repeat: int
    path: str  # how the M environments were stepped
    steps: int  # timed steps of every environment
    dt: float  # simulated seconds per step
    wall_s: float
    cpu_s: float

    @property
    def env_steps_per_s(self) -> float:
        return self.envs * self.steps / self.wall_s

    @property
    def sim_s_per_wall_s(self) -> float:
        """Simulated seconds per wall second, summed over the M environments."""
        return self.env_steps_per_s * self.dt

    def record(self) -> dict[str, Any]:
        return {**asdict(self), "env_steps_per_s": self.env_steps_per_s, "sim_s_per_wall_s": self.sim_s_per_wall_s}


# ---- fctl -------------------------------------------------------------------------------------


def vector_env_class() -> Any | None:
    """``FormationVectorEnv`` where ``fctl.envs.vector`` exists, else None (the loop)."""
    try:
        from fctl.envs.vector import FormationVectorEnv  # type: ignore[import-not-found,unused-ignore]
    except ImportError:
        return None
    return FormationVectorEnv


class LoopEnvs:
    """M ``FormationParallelEnv``s stepped one after another, reset when an episode ends."""

    path = "loop: FormationParallelEnv x M, one PyBullet client each"

    def __init__(self, mission: Path, m: int, overrides: dict[str, str]) -> None:
        from fctl.envs import FormationParallelEnv

        self.envs = [FormationParallelEnv(mission, overrides, keep_results=False) for _ in range(m)]
        for k, env in enumerate(self.envs):
            env.reset(seed=k)
        first = self.envs[0]
        self.agents = list(first.possible_agents)
        spaces = [first.action_space(a) for a in self.agents]
        self.low = np.array([s.low for s in spaces])
        self.high = np.array([s.high for s in spaces])

    def draw(self, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(self.low, self.high, size=(len(self.envs), *self.low.shape))

    def step(self, actions: np.ndarray) -> None:
        for k, env in enumerate(self.envs):
            env.step({a: actions[k, j] for j, a in enumerate(self.agents)})
            if not env.agents:
                env.reset()

    def close(self) -> None:
        for env in self.envs:
            env.close()


class VectorEnvs:
    """``FormationVectorEnv(mission, num_envs=M)``: one call steps all M (autoreset is its own)."""

    path = "vector: fctl.envs.vector.FormationVectorEnv"

    def __init__(self, cls: Any, mission: Path, m: int, overrides: dict[str, str]) -> None:
        self.env = cls(mission, num_envs=m, overrides=overrides)
        self.env.reset(seed=0)
        space = self.env.action_space
        self.low, self.high = np.asarray(space.low), np.asarray(space.high)

    def draw(self, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(self.low, self.high)

    def step(self, actions: np.ndarray) -> None:
        self.env.step(actions)

    def close(self) -> None:
        self.env.close()


def fctl_sample(mission: Path, m: int, overrides: dict[str, str], steps: int, warm: int, repeat: int) -> Sample:
    cls = vector_env_class()
    envs: LoopEnvs | VectorEnvs = LoopEnvs(mission, m, overrides) if cls is None else VectorEnvs(cls, mission, m, overrides)
    rng = np.random.default_rng(repeat)
    try:
        for _ in range(warm):
            envs.step(envs.draw(rng))
        wall, cpu = time.perf_counter(), time.process_time()
        for _ in range(steps):
            envs.step(envs.draw(rng))
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    finally:
        envs.close()
    return Sample("fctl", m, repeat, envs.path, steps, fctl_dt(mission, overrides), wall, cpu)


def fctl_dt(mission: Path, overrides: dict[str, str]) -> float:
    from fctl.dsl import compile_mission

    return 1.0 / float(compile_mission(mission, overrides).scenario.timing.control_rate)


# ---- VMAS -------------------------------------------------------------------------------------


def vmas_sample(python: str, script: Path, m: int, steps: int, warm: int, threads: int, repeat: int) -> Sample:
    done = subprocess.run(
        [python, str(script), "navigation", str(m), "--threads", str(threads),
         "--steps", str(steps), "--steps1", str(steps), "--warm", str(warm)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    r = json.loads(done.stdout.strip().splitlines()[-1])
    return Sample("vmas", m, repeat, "vmas.make_env(num_envs=M), torch CPU", int(r["steps"]), float(r["dt"]), float(r["wall_s"]), float(r["cpu_s"]))


# ---- the table --------------------------------------------------------------------------------


def spread(values: Sequence[float], fmt: Callable[[float], str]) -> str:
    """median [min, max]"""
    return f"{fmt(statistics.median(values))} [{fmt(min(values))}, {fmt(max(values))}]"


def markdown(samples: Sequence[Sample]) -> str:
    whole = "{:,.0f}".format
    lines = [
        "| M | fctl world | fctl env-steps/s | VMAS env-steps/s | fctl / VMAS | fctl sim-s/wall-s | VMAS sim-s/wall-s |",
        "|---|---|---|---|---|---|---|",
    ]
    worlds = sorted({s.sim for s in samples if s.sim != "vmas"}, key=lambda w: (w != "fctl", w))
    for m in sorted({s.envs for s in samples}):
        v = [s for s in samples if s.sim == "vmas" and s.envs == m]
        for world in worlds or ["fctl"]:
            f = [s for s in samples if s.sim == world and s.envs == m]
            row = [str(m), "pybullet" if world == "fctl" else world.removeprefix("fctl-")]
            for group in (f, v):
                row.append(spread([s.env_steps_per_s for s in group], whole) if group else "-")
            pairs = [a.env_steps_per_s / b.env_steps_per_s for a, b in zip(f, v, strict=False)]
            row.append(spread(pairs, "{:.2f}".format) if pairs else "-")
            for group in (f, v):
                row.append(spread([s.sim_s_per_wall_s for s in group], whole) if group else "-")
            lines.append("| " + " | ".join(row) + " |")
    paths = sorted({s.path for s in samples if s.sim != "vmas"})
    lines.append("")
    lines.append(f"fctl: {'; '.join(paths)}. Median [min, max] over {max(s.repeat for s in samples) + 1} repeats;")
    lines.append("sim-s/wall-s is summed over the M environments (fctl 0.05 s a step, VMAS 0.1 s).")
    return "\n".join(lines)


def steps_for(m: int, budget: int, floor: int) -> int:
    """Timed steps per environment: about ``budget`` env-steps, at least ``floor`` steps."""
    return max(floor, budget // m)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--envs", default="1,16,64,256", help="M values, e.g. 1,16,64,256,1024")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--mission", type=Path, default=ROOT / "missions" / "paper" / "fig5_serial.mission")
    ap.add_argument("--no-fan", action="store_true", help="leave the mission's obstacle sensor as it is")
    ap.add_argument("--fctl-steps", type=int, default=4000, help="env-steps per fctl measurement (about)")
    ap.add_argument("--vmas-steps", type=int, default=200, help="timed VMAS steps at M > 1 (bench_vmas.py's default)")
    ap.add_argument("--vmas-steps1", type=int, default=1000, help="timed VMAS steps at M = 1")
    ap.add_argument("--min-steps", type=int, default=20, help="timed steps per environment, at least")
    ap.add_argument("--warm", type=int, default=10)
    ap.add_argument("--vmas-python", default="", help="VMAS's python (its own venv); none: fctl only")
    ap.add_argument("--simulators", default="pybullet", help="fctl's worlds, e.g. pybullet,native (the mission's `simulator`)")
    ap.add_argument("--vmas-script", type=Path, default=VMAS_SCRIPT)
    ap.add_argument("--vmas-threads", type=int, default=1)
    ap.add_argument("--skip-fctl", action="store_true")
    ap.add_argument("--jsonl", type=Path, help="also write the JSON lines here")
    ap.add_argument("--markdown", type=Path, help="also write the table here")
    args = ap.parse_args(argv)
    args.envs = [int(x) for x in args.envs.split(",") if x]
    if not args.envs or min(args.envs) < 1 or args.repeats < 1:
        ap.error("--envs needs whole numbers >= 1 and --repeats >= 1")
    return args


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    os.environ["FCTL_CAST_THREADS"] = str(args.vmas_threads)  # both peers on the same threads
    overrides = {"dynamics": "kinematic"} if args.no_fan else dict(FAN_ON)
    cls = vector_env_class()
    print(f"# fctl environments: {'fctl.envs.vector.FormationVectorEnv' if cls else 'FormationParallelEnv in a loop (fctl.envs.vector is not importable)'}", file=sys.stderr)
    print(f"# load average at the start: {' '.join(Path('/proc/loadavg').read_text().split()[:3])}", file=sys.stderr)
    samples: list[Sample] = []
    out = args.jsonl.open("w") if args.jsonl else None
    for repeat in range(args.repeats):
        for m in args.envs:
            got = []
            if args.vmas_python:
                got.append(vmas_sample(args.vmas_python, args.vmas_script, m, args.vmas_steps1 if m == 1 else args.vmas_steps, args.warm, args.vmas_threads, repeat))
            for simulator in [] if args.skip_fctl else args.simulators.split(","):
                sample = fctl_sample(args.mission, m, {**overrides, "simulator": simulator}, steps_for(m, args.fctl_steps, args.min_steps), args.warm, repeat)
                got.append(sample if simulator == "pybullet" else dataclasses.replace(sample, sim=f"fctl-{simulator}"))
            for s in got:
                line = json.dumps(s.record())
                print(line, flush=True)
                if out:
                    print(line, file=out, flush=True)
                print(f"# repeat {repeat} M={m} {s.sim}: {s.env_steps_per_s:,.0f} env-steps/s", file=sys.stderr, flush=True)
            samples += got
    if out:
        out.close()
    print(f"# load average at the end: {' '.join(Path('/proc/loadavg').read_text().split()[:3])}", file=sys.stderr)
    table = markdown(samples)
    print(table)
    if args.markdown:
        args.markdown.write_text(table + "\n")


if __name__ == "__main__":
    main()
