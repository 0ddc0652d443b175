"""What a batch runs: the cartesian product of parameter values and seeds, one ``RunSpec`` each.

A spec is everything that decides a run's outputs (the mission file and its sha256, the
parameter overrides, the seed, the dynamics and duration), plus its folder: a readable,
deterministic name such as ``fig7/alpha_s=0.4,k=1__seed=3`` that doubles as the run id.

Typical use::

    specs = plan_batch([Path("missions/fig7.mission")], {"alpha_s": ("0.2", "0.4")}, (0, 1))
    [s.run_id for s in specs]   # ['fig7/alpha_s=0.2__seed=0', 'fig7/alpha_s=0.2__seed=1', ...]
"""

from __future__ import annotations

import hashlib
import itertools
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fctl.dsl.overrides import MAX_SWEEP_RUNS, MAX_SWEEP_VALUES
from fctl.errors import FctlError, ParameterError
from fctl.plot.kinds import PlotMode, plot_mode
from fctl.safe_names import safe_name
from fctl.seeds import MAX_SEED

# Characters kept as they are in a folder name; anything else would need quoting in a shell or
# an URL, or is not portable across file systems.
_SAFE = re.compile(r"[^A-Za-z0-9._+-]")
# Folder names longer than this are shortened (with a hash, so they stay unique): many file
# systems cap a path component at 255 bytes, and a gallery table with 300-character ids is unreadable.
_MAX_NAME = 120

# Columns of results.csv that a swept parameter must not shadow.
RESERVED = frozenset({"run_id", "mission", "seed", "status", "reason", "attempts", "run_wall_time", "group", "group_size"})

Axes = tuple[tuple[str, tuple[str, ...]], ...]


@dataclass(frozen=True)
class RunSpec:
    """One run of a batch: a mission with parameter overrides, a seed and the run options."""

    mission: Path  # absolute, so workers in another directory (or on Ray) find it
    mission_name: str  # the file's stem: the first part of the folder name
    mission_sha256: str
    parameters: tuple[tuple[str, str], ...] = ()
    seed: int | None = None  # None: the mission's own seed
    dynamics: str | None = None
    duration: float | None = None
    # fctl.plot.kinds: full, thumbs or none (True, False: full, none). Not part of the
    # identity: drawing plots does not change the outputs.
    plots: bool | PlotMode = True

    @property
    def run_id(self) -> str:
        """The run's folder below the batch directory, as a POSIX path; unique in a batch."""
        parts = [f"{_safe(k)}={_safe(v)}" for k, v in self.parameters]
        name = ",".join(parts)
        if self.seed is not None:
            name = f"{name}__seed={self.seed}" if name else f"seed={self.seed}"
        name = name or "default"
        exact = repr((self.parameters, self.seed))
        if len(name) > _MAX_NAME or any(_safe(k) != k or _safe(v) != v for k, v in self.parameters):
            # Sanitising or shortening could map two specs onto one folder; the hash keeps them apart.
            name = f"{name[:_MAX_NAME]}~{hashlib.sha256(exact.encode()).hexdigest()[:8]}"
        return f"{safe_name(self.mission_name)}/{name}"

    def identity(self) -> dict[str, Any]:
        """What a finished run must match to be reused by a later batch (stored in run.json).

        The mission's content, not its path: a checkout elsewhere reuses the same runs.
        """
        return {
            "mission_sha256": self.mission_sha256,
            "parameters": dict(self.parameters),
            "seed": self.seed,
            "dynamics": self.dynamics,
            "duration": self.duration,
        }


def _safe(text: str) -> str:
    return _SAFE.sub("_", text)


def parse_seeds(text: str) -> tuple[int, ...]:
    """``N`` (seeds 0..N-1), ``A..B`` (A to B inclusive, like a mission's ``seeds 0..9``) or ``A,B,C``.

    Seeds are 0 to 2^32 - 1 (what a mission's ``seed`` takes), at most ``MAX_SWEEP_RUNS`` of
    them; a range is spelled out only once its size is checked.
    """
    s = text.strip()
    seeds: Sequence[int]
    try:
        if ".." in s:
            a, b = (int(x) for x in s.split("..", 1))
            if a < 0 or b < a:
                raise ValueError
            seeds = range(a, b + 1)
        elif "," in s:
            seeds = tuple(int(x) for x in s.split(","))
            if min(seeds) < 0 or len(set(seeds)) != len(seeds):
                raise ValueError
        else:
            n = int(s)
            if n == 0:
                # N is a count; "0" reads as "seed 0" but would run nothing: say what to write.
                raise ParameterError(
                    "--seeds",
                    "0 seeds is no runs: a single number N counts seeds 0..N-1",
                    hint="for seed 0 alone write --seeds 1 (or --seeds 0..0)",
                )
            if n < 0:
                raise ValueError
            seeds = range(n)
    except ValueError:
        raise ParameterError(
            "--seeds", f"expected N, A..B or A,B,C with seeds >= 0, got {text!r}"
        ) from None
    if len(seeds) > MAX_SWEEP_RUNS:
        raise ParameterError("--seeds", f"{len(seeds)} seeds are more than a batch's {MAX_SWEEP_RUNS} runs")
    if max(seeds) > MAX_SEED:
        raise ParameterError("--seeds", f"seeds go from 0 to {MAX_SEED}, got {max(seeds)}")
    return tuple(seeds)


def parse_sweeps(pairs: Sequence[tuple[str, str]]) -> Axes:
    """``--set NAME=V1,V2`` pairs as ordered axes; a name may appear once, values are not empty."""
    axes: dict[str, tuple[str, ...]] = {}
    for name, text in pairs:
        values = tuple(v.strip() for v in text.split(","))
        if not all(values):
            raise ParameterError(name, f"empty value in --set {name}={text}")
        if len(set(values)) != len(values):
            raise ParameterError(name, f"repeated value in --set {name}={text}")
        if name in RESERVED:
            hint = "sweep seeds with --seeds" if name == "seed" else None
            raise ParameterError(name, "cannot be swept with --set", hint=hint)
        if name in axes:
            raise ParameterError(name, "given twice with --set (list every value once: NAME=V1,V2)")
        if len(values) > MAX_SWEEP_VALUES:
            raise ParameterError(name, f"{len(values)} values are more than {MAX_SWEEP_VALUES}")
        axes[name] = values
    return tuple(axes.items())


def mission_sha256(path: Path) -> str:
    """The mission file's sha256, covering the files its ``use`` statements load."""
    from fctl.dsl.uses import file_sha256

    try:
        return file_sha256(path)
    except FctlError:  # unreadable: the run fails with the mission's error, planned all the same
        return hashlib.sha256(path.read_bytes()).hexdigest()


SweepReader = Callable[[Path], tuple[Axes, tuple[int, ...]]]


def declared_sweep(path: Path) -> tuple[Axes, tuple[int, ...]]:
    """The ``sweep`` a mission declares (empty axes and seeds when it declares none).

    A mission that does not compile contributes no sweep: its runs are still planned (from the
    command line) so that each fails with the mission's error and is reported like any other.
    """
    from fctl.dsl import compile_mission

    try:
        sweep = compile_mission(path, {}).sweep
    except FctlError:
        return (), ()
    if sweep is None:
        return (), ()
    return tuple((k, tuple(vs)) for k, vs in sweep.parameters.items()), tuple(sweep.seeds)


def plan_batch(
    missions: Sequence[Path],
    sweeps: Axes | Mapping[str, Sequence[str]] = (),
    seeds: Sequence[int] | None = None,
    *,
    dynamics: str | None = None,
    duration: float | None = None,
    plots: bool | PlotMode = True,
    read_sweep: SweepReader = declared_sweep,
) -> list[RunSpec]:
    """Every run of a batch, missions in the given order, then parameters, seeds innermost.

    ``sweeps`` and ``seeds`` come from the command line; a mission's declared sweep fills in
    whichever of the two the command line leaves out (``read_sweep`` reads it, and is only called
    then). Without any seeds each run keeps the mission's own seed.
    """
    from fctl.run import option_conflicts

    axes = tuple(sweeps.items()) if isinstance(sweeps, Mapping) else tuple(sweeps)
    mode = plot_mode(plots)
    specs: list[RunSpec] = []
    total = 0
    # A mission named twice (as a file and inside a folder) is run once.
    for mission in dict.fromkeys(p.resolve() for p in missions):
        m_axes, m_seeds = axes, seeds
        if not axes or seeds is None:
            declared_axes, declared_seeds = read_sweep(mission)
            m_axes = axes or declared_axes
            m_seeds = m_seeds if m_seeds is not None else (declared_seeds or None)
        # A swept duration under --duration would run every value at --duration, while
        # results.csv listed the swept values.
        option_conflicts((name for name, _ in m_axes), dynamics=dynamics, duration=duration)
        # Counted before anything is built: three 1000-value axes are 1e9 specs.
        total += math.prod(len(vs) for _, vs in m_axes) * (len(m_seeds) if m_seeds else 1)
        if total > MAX_SWEEP_RUNS:
            raise ParameterError(
                "batch",
                f"{total} runs or more are planned, over the limit of {MAX_SWEEP_RUNS}",
                hint="fewer values per --set, fewer --seeds, or several batches",
            )
        sha = mission_sha256(mission)
        names = [name for name, _ in m_axes]
        for values in itertools.product(*(vs for _, vs in m_axes)):
            for seed in m_seeds if m_seeds is not None else (None,):
                specs.append(
                    RunSpec(
                        mission=mission,
                        mission_name=mission.stem,
                        mission_sha256=sha,
                        parameters=tuple(zip(names, values, strict=True)),
                        seed=seed,
                        dynamics=dynamics,
                        duration=duration,
                        plots=mode,
                    )
                )
    seen: dict[str, RunSpec] = {}
    for spec in specs:
        other = seen.setdefault(spec.run_id, spec)
        if other is not spec:
            raise ParameterError(
                "missions",
                f"{other.mission} and {spec.mission} would share the run folder {spec.run_id}",
                hint="give each mission of a batch its own file name",
            )
    return specs
