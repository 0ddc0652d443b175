"""Running one mission end to end: compile, simulate, check expectations, draw plots.

The CLI's ``fctl run``, ``fctl test``, the pytest plugin and every batch worker call
``run_mission``; it writes only under ``out_dir`` and returns a ``RunOutcome``: what kind of
end the run had (ok, an expectation failed, the run failed, a usage or mission error), the
summary and the message. Exit statuses are the command line's business (``fctl.cli.status``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from fctl.choices import PARQUET, TRAJECTORY_FORMATS
from fctl.errors import FctlError, ParameterError, PathError
from fctl.plot.kinds import PlotMode, plot_mode
from fctl.provenance import summary_extra
from fctl.results.record import WARN_OUTPUT_BYTES

# How a run ended: every expectation held; one failed (the run itself completed); the run
# failed (it stopped early, a write or the user's code failed, its figures were not drawn);
# the mission or an option was wrong, so nothing ran.
RunKind = Literal["ok", "expectation_failed", "failed", "usage_error"]


@dataclass(frozen=True)
class RunOptions:
    out_dir: Path | None = None
    overrides: tuple[tuple[str, str], ...] = ()
    seed: int | None = None
    dynamics: str | None = None
    duration: float | None = None
    simulator: str | None = None  # pybullet or native (fctl.choices.SIMULATORS); None: the mission's
    # True/"full": every figure (fctl.plot.draw_run); "thumbs": only the gallery's thumbnails
    # (fctl.plot.thumbs, what fctl batch draws by default); False/"none": no figures.
    plots: bool | PlotMode = True
    formats: tuple[str, ...] = ("png",)
    gui: Any = None  # a fctl.sim.gui.GuiView to watch the run through (the same run)
    log_rays: bool = False  # also write sensed.npz: every obstacle ray's hit, every sight line
    # Runs whose trajectory file would exceed fctl.results.record.MAX_OUTPUT_BYTES are refused unless set.
    allow_large_output: bool = False
    trajectory: str | None = None  # csv or parquet (fctl.choices.TRAJECTORY_FORMATS); None: the mission's
    # Above this expected trajectory.csv size (bytes) run_mission warns before the run and
    # suggests Parquet or a lower log rate (fctl.dsl.files.output_warning); None: never.
    warn_output: float | None = WARN_OUTPUT_BYTES


# Options of fctl run / fctl batch that set what a --set NAME=... could set too.
OPTION_NAMES = ("seed", "dynamics", "duration", "simulator", "trajectory")


def option_conflicts(names: Iterable[str], **options: object) -> None:
    """Refuse ``--set NAME=...`` together with the option ``--NAME``: one of them would be ignored.

    ``options`` are the command's ``seed``, ``dynamics``, ``duration``, ``simulator``,
    ``trajectory`` values (None: not given).
    """
    given = {n for n, v in options.items() if n in OPTION_NAMES and v is not None}
    for name in names:
        if name in given:
            raise ParameterError(
                f"--set {name}",
                f"conflicts with --{name}; give the value once",
                hint=f"sweep it with --set {name}=A,B or fix it with --{name}, not both",
            )


@dataclass(frozen=True)
class RunOutcome:
    """How one run ended: its ``kind``, where it wrote, its summary and what went wrong."""

    kind: RunKind
    out_dir: Path | None
    summary: dict[str, Any]
    message: str = ""
    interrupted: bool = False  # stopped by an interrupt (or a failed write): draw nothing more

    @property
    def ok(self) -> bool:
        return self.kind == "ok"


def default_out_dir(name: str) -> Path:
    """``runs/<name>``, with the name made safe: it can never be ``..`` or a path."""
    from fctl.safe_names import child_folder

    return child_folder(Path("runs"), name)


def run_mission(
    path: Path,
    options: RunOptions,
    progress: Callable[[float, float], None] | None = None,
    announce: Callable[[str], object] | None = None,
    warn: Callable[[str], object] | None = None,
) -> RunOutcome:
    """Compile and run one mission file; never raises for a user's mistake.

    ``announce`` receives one line before the run starts: the expected output size; ``warn``
    one more where the expected trajectory.csv passes ``options.warn_output`` (what to do
    about it).

    The output folder is claimed (``fctl.results.outdir.claim``) for the whole run: a second writer into
    it is refused (exit 2) instead of mixing its files with this run's.
    """
    from fctl.results.outdir import claim

    try:
        compiled, scenario = prepare_scenario(path, options)
        out_dir = options.out_dir or default_out_dir(compiled.name)
        if announce is not None:
            from fctl.dsl.files import output_note

            announce(f"{path}: {output_note(scenario)} -> {out_dir}")
        if warn is not None and options.warn_output is not None:
            from fctl.dsl.files import output_warning

            warning = output_warning(scenario, options.warn_output)
            if warning is not None:
                warn(f"{path}: warning: {warning}")
        with claim(out_dir):
            return _run_claimed(path, compiled, scenario, out_dir, options, progress)
    except FctlError as err:
        return RunOutcome("usage_error", None, {}, str(err))


def check_output_size(scenario: Any, allow: bool) -> None:
    """Refuse a run whose trajectory file would exceed ``MAX_OUTPUT_BYTES``, unless ``allow``."""
    from fctl.results.record import MAX_OUTPUT_BYTES, expected_file, human_bytes

    _, rows, size = expected_file(scenario)
    if size > MAX_OUTPUT_BYTES and not allow:
        raise PathError(
            scenario.source or scenario.name,
            f"the run would write about {human_bytes(size)} "
            f"({rows:,} trajectory rows), over the limit of {human_bytes(MAX_OUTPUT_BYTES)}",
            hint="lower the team size, the duration or rates.log, or pass --allow-large-output",
        )


def prepare_scenario(path: Path, options: RunOptions) -> tuple[Any, Any]:
    """The compiled mission and its scenario under ``options``, as ``run_mission`` runs it;
    raises ``FctlError`` for a wrong mission or option (``run_mission``'s usage errors)."""
    from fctl.dsl import compile_mission

    overrides = dict(options.overrides)
    option_conflicts(overrides, seed=options.seed, dynamics=options.dynamics, duration=options.duration, simulator=options.simulator, trajectory=options.trajectory)
    plot_mode(options.plots)  # a bad mode is refused before the run, not after it
    if options.seed is not None:
        overrides["seed"] = str(options.seed)
    if options.duration is not None:
        overrides["duration"] = repr(float(options.duration))
    compiled = compile_mission(path, overrides)
    scenario = compiled.scenario
    if options.dynamics is not None:
        scenario = dataclasses.replace(scenario, dynamics=options.dynamics)  # type: ignore[arg-type]
    if options.simulator is not None:
        scenario = dataclasses.replace(scenario, simulator=options.simulator)  # type: ignore[arg-type]
    if options.dynamics is not None or options.simulator is not None:
        from fctl.scenario.spec import simulator_problem

        problem = simulator_problem(scenario.simulator, scenario.dynamics)
        if problem is not None:
            raise ParameterError("--simulator", problem, hint="run it with --dynamics kinematic, or with --simulator pybullet")
    if options.trajectory is not None:
        if options.trajectory not in TRAJECTORY_FORMATS:
            raise ParameterError("--trajectory", f"must be {' or '.join(TRAJECTORY_FORMATS)}, got {options.trajectory!r}")
        scenario = dataclasses.replace(scenario, trajectory=options.trajectory)  # type: ignore[arg-type]
    if scenario.trajectory == PARQUET:
        from fctl.results.parquet import require_pyarrow

        require_pyarrow()  # refused before the run, not at its first logged tick
    check_output_size(scenario, options.allow_large_output)
    return compiled, scenario


def _run_claimed(
    path: Path,
    compiled: Any,
    scenario: Any,
    out_dir: Path,
    options: RunOptions,
    progress: Callable[[float, float], None] | None,
) -> RunOutcome:
    from fctl.engine.kernel import UserCodeError
    from fctl.engine.observers import SensedRaysWriter
    from fctl.sim.loop import Interrupted, simulate

    extra = summary_extra(path, compiled, scenario)
    try:
        watchers = [SensedRaysWriter(out_dir)] if options.log_rays else []
        results = simulate(
            scenario,
            out_dir=out_dir,
            keep_arrays=False,
            progress=progress,
            extra_summary=extra,
            gui=options.gui,
            observers=watchers,
        )
        summary = results.summary
    except Interrupted as err:
        return interrupted_outcome(out_dir, err)
    except OSError as err:
        return write_failed_outcome(out_dir, err)
    except UserCodeError as err:
        return user_code_outcome(out_dir, err)

    return conclude_run(compiled, out_dir, options, summary)


def write_failed_outcome(out_dir: Path, err: OSError) -> RunOutcome:
    """A run a failed write stopped (a full disk): its summary so far, and which file."""
    return RunOutcome("failed", out_dir, _read_summary(out_dir), _write_error(out_dir, err), interrupted=True)


def user_code_outcome(out_dir: Path, err: Exception) -> RunOutcome:
    """A run the user's code ended mid-run: a run failure (their traceback), outputs kept."""
    return RunOutcome("failed", out_dir, _read_summary(out_dir), str(err))


def interrupted_outcome(out_dir: Path, err: Exception) -> RunOutcome:
    """A run that stopped early: why, from its summary (a full disk names the file), or ``err``."""
    summary = _read_summary(out_dir)
    stopped = summary.get("stopped")
    text = f"{out_dir}: error: the run stopped early: {stopped}" if stopped else str(err)
    return RunOutcome("failed", out_dir, summary, text, interrupted=True)


def conclude_run(compiled: Any, out_dir: Path, options: RunOptions, summary: dict[str, Any]) -> RunOutcome:
    """After a completed simulation: check the expectations, rewrite summary.json, draw."""
    from fctl.expect import evaluate
    from fctl.results.record import write_json

    kind: RunKind = "ok"
    message = ""
    try:
        outcomes = evaluate(compiled.expectations, out_dir)
        # "passed" is null for a clause not evaluated (its window lies past the run's end);
        # "status" says passed, failed or not_evaluated.
        summary["expectations"] = [
            {"name": o.name, "passed": o.passed, "detail": o.detail, "status": o.status}
            for o in outcomes
        ]
        summary["expectations_passed"] = all(o.status != "failed" for o in outcomes)
        write_json(out_dir / "summary.json", summary)
    except OSError as err:
        return RunOutcome("failed", out_dir, summary, _write_error(out_dir, err))
    failed = [o for o in outcomes if o.status == "failed"]
    if failed:
        kind = "expectation_failed"
        message = "; ".join(f"expectation failed: {o.name}: {o.detail}" for o in failed)
    mode = plot_mode(options.plots)
    if mode != "none":
        problem = _draw(out_dir, options.formats, mode)
        if problem:
            message = "; ".join(m for m in (message, problem) if m)
            return RunOutcome("failed", out_dir, summary, message, interrupted=True)
    return RunOutcome(kind, out_dir, summary, message)


def _draw(out_dir: Path, formats: tuple[str, ...], mode: PlotMode = "full") -> str:
    """Draw the run's figures (``mode`` full or thumbs): all of them, or (interrupted, disk
    full) none and why."""
    from fctl.results.record import clear_figures

    try:
        if mode == "thumbs":
            from fctl.plot.thumbs import draw_thumbnails

            draw_thumbnails(out_dir)
        else:
            from fctl.plot import draw_run

            draw_run(out_dir, formats=formats)
    except (KeyboardInterrupt, OSError) as err:
        # Some figures but not others would pass for a finished set: remove them all.
        clear_figures(out_dir)
        why = "interrupted" if isinstance(err, KeyboardInterrupt) else (err.strerror or str(err))
        return (
            f"{out_dir}: error: drawing the figures failed ({why}); the run's data is complete, "
            f"redraw them with: fctl plot {out_dir}"
        )
    return ""


def _write_error(out_dir: Path, err: OSError) -> str:
    where = err.filename or out_dir
    return f"{where}: error: cannot write the run: {err.strerror or err}"


def _read_summary(out_dir: Path) -> dict[str, Any]:
    from fctl.results.files import try_read_json

    return try_read_json(out_dir / "summary.json") or {}
