"""Running one mission end to end: compile, simulate, check expectations, draw plots.

The CLI's ``fctl run`` and every batch worker call ``run_mission``; it writes only under
``out_dir`` and returns an exit status (0 success, 1 an expectation failed or the run did not
complete, 2 a mission error) with the summary.
"""

from __future__ import annotations

import dataclasses
import json
import platform
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fctl.errors import FctlError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2


@dataclass(frozen=True)
class RunOptions:
    out_dir: Path | None = None
    overrides: tuple[tuple[str, str], ...] = ()
    seed: int | None = None
    dynamics: str | None = None
    duration: float | None = None
    plots: bool = True
    formats: tuple[str, ...] = ("png",)
    gui: Any = None  # a fctl.sim.gui.GuiView to watch the run through (the same run)


@dataclass(frozen=True)
class RunOutcome:
    status: int
    out_dir: Path | None
    summary: dict[str, Any]
    message: str = ""


def versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in ("fctl", "pybullet", "numpy"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "unknown"
    return out


def default_out_dir(name: str) -> Path:
    return Path("runs") / name


def run_mission(
    path: Path,
    options: RunOptions,
    progress: Callable[[float, float], None] | None = None,
) -> RunOutcome:
    """Compile and run one mission file; never raises for a user's mistake."""
    from fctl.dsl import compile_mission
    from fctl.engine.kernel import UserCodeError
    from fctl.expect import evaluate
    from fctl.record import write_json
    from fctl.sim.loop import Interrupted, simulate

    overrides = dict(options.overrides)
    if options.seed is not None:
        overrides["seed"] = str(options.seed)
    if options.duration is not None:
        overrides["duration"] = repr(float(options.duration))
    try:
        compiled = compile_mission(path, overrides)
    except FctlError as err:
        return RunOutcome(EXIT_USAGE, None, {}, str(err))
    scenario = compiled.scenario
    if options.dynamics is not None:
        scenario = dataclasses.replace(scenario, dynamics=options.dynamics)  # type: ignore[arg-type]
    out_dir = options.out_dir or default_out_dir(compiled.name)
    extra = {
        "mission": str(path),
        "mission_sha256": compiled.sha256,
        "parameters": compiled.parameters,
        "versions": versions(),
    }
    status = EXIT_OK
    message = ""
    try:
        results = simulate(
            scenario, out_dir=out_dir, keep_arrays=False, progress=progress, extra_summary=extra, gui=options.gui
        )
        summary = results.summary
    except Interrupted as err:
        summary = _read_summary(out_dir)
        return RunOutcome(EXIT_FAILED, out_dir, summary, str(err))
    except UserCodeError as err:
        # The user's law failed mid-run: a run failure (their traceback), outputs kept.
        return RunOutcome(EXIT_FAILED, out_dir, _read_summary(out_dir), str(err))
    except FctlError as err:
        return RunOutcome(EXIT_USAGE, out_dir, {}, str(err))

    outcomes = evaluate(compiled.expectations, out_dir)
    summary["expectations"] = [
        {"name": o.name, "passed": bool(o.passed), "detail": o.detail} for o in outcomes
    ]
    summary["expectations_passed"] = all(o.passed for o in outcomes)
    write_json(out_dir / "summary.json", summary)
    failed = [o for o in outcomes if not o.passed]
    if failed:
        status = EXIT_FAILED
        message = "; ".join(f"expectation failed: {o.name}: {o.detail}" for o in failed)
    if options.plots:
        from fctl.plot import draw_run

        draw_run(out_dir, formats=options.formats)
    return RunOutcome(status, out_dir, summary, message)


def _read_summary(out_dir: Path) -> dict[str, Any]:
    try:
        data = json.loads((out_dir / "summary.json").read_text())
        return data if isinstance(data, dict) else {}
    except (OSError, ValueError):
        return {}
