"""The paper's experiments, reproduced: ``python -m fctl.reproduce [--out DIR] [--docs]``.

Runs the missions of ``missions/paper/`` (Fig. 5, 6(a)-(c), 7), ``missions/theory/`` and
``missions/examples/`` into ``DIR/runs/``, draws the report's figures into ``DIR/images/``,
measures each run (convergence time, clearances, lost targets, switches, time per mode) and
writes ``DIR/reproduction.md``: docs/reproduction.md with every generated part refreshed.
``--docs`` also writes the result over docs/reproduction.md and docs/images/.

Generated parts of the report are marked, so the prose around them stays hand-written:
a table between ``<!-- begin:NAME -->`` and ``<!-- end:NAME -->``, a number between
``<!--v:KEY-->`` and ``<!--/v-->``.

Typical use::

    python -m fctl.reproduce --out runs/reproduce     # then read runs/reproduce/reproduction.md
    python -m fctl.reproduce --docs                   # refresh docs/reproduction.md and images
"""

from __future__ import annotations

import json
import math
import re
import shutil
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fctl.paths import data_root
from fctl.results import RunData, load_run, measures, open_run

# The paper's d0; "converged" means within 5 % of it (the report's convergence criterion).
D0 = 0.8
TOLERANCE = 0.05 * D0
# Figures for the report: small enough that all of docs/images/ stays well under 2 MB.
DPI = 100
TALL = (7.0, 5.0)
WIDE = (11.0, 3.2)
# The README's rendered frame of Fig. 7: the last tick, with the trails of the whole run.
RENDER_SIZE = (960, 540)


@dataclass(frozen=True)
class Figure:
    """One figure of the paper: its mission and the images the report shows of it."""

    key: str
    mission: str  # relative to the data root
    size: tuple[float, float]
    images: tuple[str, ...] = ("trajectory", "errors")


FIGURES: tuple[Figure, ...] = (
    Figure("fig5", "missions/paper/fig5_serial.mission", TALL),
    Figure("fig6a", "missions/paper/fig6a.mission", WIDE),
    Figure("fig6b", "missions/paper/fig6b.mission", WIDE),
    Figure("fig6c", "missions/paper/fig6c.mission", WIDE),
    Figure(
        "fig7", "missions/paper/fig7_switching.mission", TALL, ("trajectory", "errors", "modes")
    ),
)
OTHER_FOLDERS = ("missions/theory", "missions/examples")


# ---- measuring a run ----------------------------------------------------------------------


def position_error(run: RunData) -> np.ndarray:
    """(T, N) formation position error against the active set-point (0 for the leader)."""
    err = measures.position_error(run.d, run.beta, run.d0, run.beta0)
    return np.where(run.target > 0, err, 0.0)


def settle_time(t: np.ndarray, err: np.ndarray, tol: float = TOLERANCE) -> float | None:
    """The time from which ``err`` stays at or below ``tol`` to the end; None if it ends above."""
    above = np.flatnonzero(err > tol)
    if above.size == 0:
        return float(t[0])
    k = int(above[-1])
    return None if k == t.size - 1 else float(t[k + 1])


def intervals(t: np.ndarray, codes: np.ndarray, code: int) -> list[tuple[float, float]]:
    """(start, end) times of the stretches where ``codes == code``; a stretch ends when the
    next one starts (or at the end of the run)."""
    on = np.r_[False, codes == code, False]
    edges = np.flatnonzero(np.diff(on.astype(np.int8)))
    last = t.size - 1
    return [
        (float(t[a]), float(t[min(b, last)])) for a, b in zip(edges[::2], edges[1::2], strict=True)
    ]


def omega_peaks(
    t: np.ndarray, omega: np.ndarray, floor: float = 0.1, apart: float = 5.0, count: int = 6
) -> list[tuple[float, float]]:
    """(time, |omega|) of the largest turn-rate peaks above ``floor`` rad/s, at least ``apart`` s
    from each other, in time order: where a robot makes its sharpest manoeuvres."""
    w = np.nan_to_num(np.abs(omega))
    picked: list[int] = []
    for k in np.argsort(-w, kind="stable"):
        if w[k] < floor or len(picked) == count:
            break
        if all(abs(t[k] - t[j]) > apart for j in picked):
            picked.append(int(k))
    return [(float(t[k]), float(w[k])) for k in sorted(picked)]


def closest_pair(run: RunData) -> tuple[float, int, int, float]:
    """(distance, robot a, robot b, time) of the closest approach of two robot centres."""
    return measures.closest_pair(run.t, run.robots, run.x, run.y)


def closest_obstacle(run: RunData) -> tuple[float, int, float] | None:
    """(clearance, robot, time): the smallest distance from a robot's edge to an obstacle."""
    from fctl.scenario.world import World

    world = World.from_dict(run.scene["world"])
    return measures.closest_obstacle(world, run.t, run.robots, run.x, run.y, run.robot_radii)


def measure(run: RunData) -> dict[str, Any]:
    """Every number the report gives for one run, JSON-ready."""
    err = position_error(run)
    s = run.summary
    pair = closest_pair(run)
    obstacle = closest_obstacle(run)
    robots: dict[str, Any] = {}
    for i, rid in enumerate(run.robots):
        key = str(int(rid))
        entry: dict[str, Any] = {
            "switches": int(s.get("switches", {}).get(key, 0)),
            "mode_time": {
                m: round(float(v), 2) for m, v in s.get("mode_time", {}).get(key, {}).items()
            },
            "intervals": {
                name: intervals(run.t, run.mode[:, i], c)
                for c, name in enumerate(run.mode_names)
                if np.any(run.mode[:, i] == c)
            },
            "max_abs_omega": float(np.nanmax(np.abs(run.omega[:, i]))),
            "omega_peaks": omega_peaks(run.t, run.omega[:, i]),
        }
        if i in run.followers():
            e = err[:, i]
            along = run.d[:, i] * np.cos(run.beta[:, i])
            entry.update(
                settle=settle_time(run.t, e),
                max_error=float(np.nanmax(e)),
                final_error=float(e[-1]),
                # How far the target is ahead of the follower along its heading.
                behind=[float(np.nanmin(along)), float(np.nanmax(along))],
                lost=sum(
                    1
                    for ev in run.events
                    if ev.get("kind") == "target_lost" and ev.get("robot") == int(rid)
                ),
            )
        robots[key] = entry
    return {
        "duration": float(run.t[-1]),
        "dynamics": s.get("dynamics"),
        "collisions": int(s.get("collisions", 0)),
        "lost": int(s.get("lost_count", 0)),
        "numeric": sum(1 for ev in run.events if ev.get("kind") == "numeric"),
        "min_robot_distance": {"d": pair[0], "robots": [pair[1], pair[2]], "t": pair[3]},
        "min_obstacle_clearance": None
        if obstacle is None
        else {"d": obstacle[0], "robot": obstacle[1], "t": obstacle[2]},
        "robots": robots,
        "expectations": s.get("expectations", []),
    }


# ---- tables -------------------------------------------------------------------------------


def _f(x: float | None, digits: int = 3) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def _t(x: float | None) -> str:
    return "never (above at the end)" if x is None else f"{x:.1f} s"


def _spans(spans: Sequence[tuple[float, float]]) -> str:
    return ", ".join(f"[{a:.1f}, {b:.1f}]" for a, b in spans) or "—"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def summary_table(m: Mapping[str, Any]) -> str:
    pair = m["min_robot_distance"]
    ob = m["min_obstacle_clearance"]
    rows = [
        ["duration, dynamics", f"{m['duration']:.0f} s, {m['dynamics']}"],
        ["collisions", str(m["collisions"])],
        ["targets lost (events)", str(m["lost"])],
        [
            "min distance between robot centres",
            f"{pair['d']:.3f} m (R{pair['robots'][0]}–R{pair['robots'][1]}, t = {pair['t']:.1f} s)",
        ],
        [
            "min clearance robot edge – obstacle",
            "no obstacles"
            if ob is None
            else f"{ob['d']:.3f} m (R{ob['robot']}, t = {ob['t']:.1f} s)",
        ],
        ["saturated serial commands ('numeric' events)", str(m["numeric"])],
    ]
    return _table(["measure", "value"], rows)


def robot_table(m: Mapping[str, Any], modes: Sequence[str]) -> str:
    header = [
        "robot",
        "switches",
        *[f"time in {n}" for n in modes],
        "within 5 % of d0 from",
        "max error",
        "final error",
        "lost",
    ]
    rows = []
    for key, r in m["robots"].items():
        follower = "settle" in r
        rows.append(
            [
                f"R{key}" + ("" if follower else " (leader)"),
                str(r["switches"]),
                *[f"{r['mode_time'].get(n, 0.0):.1f} s" for n in modes],
                _t(r["settle"]) if follower else "—",
                f"{_f(r['max_error'])} m" if follower else "—",
                f"{_f(r['final_error'])} m" if follower else "—",
                str(r["lost"]) if follower else "—",
            ]
        )
    return _table(header, rows)


def intervals_table(m: Mapping[str, Any], modes: Sequence[str]) -> str:
    rows = [
        [f"R{key}", *[_spans(r["intervals"].get(n, [])) for n in modes]]
        for key, r in m["robots"].items()
    ]
    return _table(["robot", *[f"{n} [s]" for n in modes]], rows)


def fig6_table(ms: Mapping[str, Mapping[str, Any]], weights: Mapping[str, str]) -> str:
    rows = []
    for key, m in ms.items():
        r4 = m["robots"]["4"]
        ob = m["min_obstacle_clearance"]
        spans = r4["intervals"].get("navigate", [])
        rows.append(
            [
                key[-1],
                weights[key],
                f"{len(spans)} ({sum(b - a for a, b in spans):.0f} s)",
                f"{ob['d']:.3f} m",
                f"{m['min_robot_distance']['d']:.3f} m",
                f"{r4['max_error']:.3f} m",
                f"{r4['behind'][0]:+.2f} … {r4['behind'][1]:+.2f} m",
                f"{r4['final_error']:.3f} m",
                f"{r4['max_abs_omega']:.2f} rad/s",
                str(m["collisions"]),
                str(m["lost"]),
            ]
        )
    header = [
        "Fig. 6",
        "beta_a, alpha_s; k1, k2; threshold",
        "R4 avoidance intervals (total)",
        "min wall clearance",
        "min R3–R4",
        "R4 max error",
        "R4 behind R3 (min … max)",
        "R4 final error",
        "R4 max abs(omega)",
        "collisions",
        "lost",
    ]
    return _table(header, rows)


def _verdict(e: Mapping[str, Any]) -> str:
    if e.get("status") == "not_evaluated":
        return "not evaluated"
    return "pass" if e["passed"] else "FAIL"


def expectations_table(results: Mapping[str, Mapping[str, Any]]) -> str:
    rows = []
    for name, m in results.items():
        for e in m["expectations"]:
            rows.append(
                [name, _verdict(e), f"`expect {e['name']}`", e["detail"]]
            )
    return _table(["mission", "", "expectation", "measured"], rows)


# ---- running and drawing ------------------------------------------------------------------


def run(mission: Path, out: Path) -> tuple[bool, str]:
    """Run one mission into ``out`` (no plots); (all expectations met, message)."""
    from fctl.run import RunOptions, run_mission

    outcome = run_mission(mission, RunOptions(out_dir=out, plots=False))
    return outcome.ok, outcome.message


def draw(fig: Figure, run_dir: Path, images: Path) -> list[Path]:
    """The report's images of one figure: ``images/<key>_<kind>.png``."""
    from fctl.plot.errors import plot_errors
    from fctl.plot.figure import save_figure
    from fctl.plot.modes import plot_modes
    from fctl.plot.trajectory import plot_trajectory

    plots: dict[str, Callable[..., Any]] = {
        "trajectory": plot_trajectory,
        "errors": plot_errors,
        "modes": plot_modes,
    }
    r = load_run(run_dir)
    written: list[Path] = []
    for kind in fig.images:
        size = fig.size if kind == "trajectory" else TALL
        figure = plots[kind](r, size=size, dpi=DPI, title=f"{fig.key}: {kind}")
        written += save_figure(figure, images, f"{fig.key}_{kind}", ("png",))
    return written


def render_frame(run_dir: Path, images: Path, scratch: Path) -> Path:
    """The run's last tick from above, with trails: ``images/fig7_render.png``.

    The same image as ``fctl render RUN --camera top --stride T --size 960x540 --overlay
    trails`` with T the mission's duration (frames at t = 0 and t = T; the second one).
    """
    from fctl.render import render_run

    end = float(load_run(run_dir).t[-1])
    frames = render_run(
        run_dir,
        scratch,
        camera="top",
        size=RENDER_SIZE,
        overlays=("trails",),
        gif=False,
        every=end,
    )
    target = images / "fig7_render.png"
    shutil.copyfile(frames[-1], target)
    return target


# ---- the report ---------------------------------------------------------------------------

_BLOCK = re.compile(r"(<!-- begin:(?P<name>[\w.-]+) -->\n)(?:.*?\n)?(<!-- end:(?P=name) -->)", re.S)
_VALUE = re.compile(r"(<!--v:(?P<key>[\w.-]+)-->).*?(<!--/v-->)")


def fill(template: str, blocks: Mapping[str, str], values: Mapping[str, str]) -> str:
    """The template with every marked block and value replaced; unknown names are errors."""

    def block(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in blocks:
            raise KeyError(f"the report has a block {name!r} that nothing generates")
        return m.group(1) + blocks[name].rstrip("\n") + "\n" + m.group(3)

    def value(m: re.Match[str]) -> str:
        key = m.group("key")
        if key not in values:
            raise KeyError(f"the report has a value {key!r} that nothing generates")
        return m.group(1) + values[key] + m.group(3)

    return _VALUE.sub(value, _BLOCK.sub(block, template))


def report_parts(
    measured: Mapping[str, Mapping[str, Any]], modes: Mapping[str, Sequence[str]]
) -> tuple[dict[str, str], dict[str, str]]:
    """The generated tables and inline values of docs/reproduction.md."""
    blocks: dict[str, str] = {}
    values: dict[str, str] = {}
    for fig in FIGURES:
        m = measured[fig.key]
        blocks[f"{fig.key}.summary"] = summary_table(m)
        blocks[f"{fig.key}.robots"] = robot_table(m, modes[fig.key])
        ob = m["min_obstacle_clearance"]
        values[f"{fig.key}.min_distance"] = _f(m["min_robot_distance"]["d"])
        values[f"{fig.key}.min_clearance"] = _f(ob["d"] if ob else None)
        values[f"{fig.key}.lost"] = str(m["lost"])
        values[f"{fig.key}.collisions"] = str(m["collisions"])
        settles = [r["settle"] for r in m["robots"].values() if "settle" in r]
        values[f"{fig.key}.settle"] = (
            "—" if any(s is None for s in settles) else f"{max(settles):.1f}"
        )
        finals = [r["final_error"] for r in m["robots"].values() if "final_error" in r]
        values[f"{fig.key}.final_error"] = _f(max(finals), 2)
        for key, r in m["robots"].items():
            if "final_error" in r:
                values[f"{fig.key}.R{key}.final_error"] = _f(r["final_error"], 2)
                values[f"{fig.key}.R{key}.max_error"] = _f(r["max_error"], 2)
            values[f"{fig.key}.R{key}.peaks"] = (
                ", ".join(f"{w:.2f} rad/s at {t:.0f} s" for t, w in r["omega_peaks"]) or "none"
            )
            for mode, spans in r["intervals"].items():
                values[f"{fig.key}.R{key}.{mode}"] = _spans(spans)
    blocks["fig7.intervals"] = intervals_table(measured["fig7"], modes["fig7"])
    weights = {
        key: text
        for key, text in (
            ("fig6a", "0.3, 0.9; 0.3, 0.75; 0.4 m"),
            ("fig6b", "0.6, 0.5; 0.1, 0.5; 0.6 m"),
            ("fig6c", "0.8, 0.3; 0.1, 0.5; 0.6 m"),
        )
    }
    blocks["fig6.compare"] = fig6_table({k: measured[k] for k in weights}, weights)
    others = {k: v for k, v in measured.items() if k not in {f.key for f in FIGURES}}
    blocks["missions.expectations"] = expectations_table(others)
    return blocks, values


def reproduce(
    out: Path, docs: bool = False, log: Callable[[str], None] | None = None
) -> list[str]:
    """Run, measure, draw and write the report; the missions whose expectations failed
    (none: every expectation of every mission held). ``log`` gets one line per step."""
    if log is None:
        log = _quiet
    root = data_root()
    runs, images = out / "runs", out / "images"
    images.mkdir(parents=True, exist_ok=True)
    figures = {f.key for f in FIGURES}
    missions: dict[str, Path] = {f.key: root / f.mission for f in FIGURES}
    for folder in OTHER_FOLDERS:
        for path in sorted((root / folder).glob("*.mission")):
            missions[path.stem] = path
    failed = []
    measured: dict[str, dict[str, Any]] = {}
    modes: dict[str, list[str]] = {}
    for key, path in missions.items():
        ok, message = run(path, runs / key)
        log(
            f"{'PASS' if ok else 'FAIL'}  {path.relative_to(root)}"
            + (f"  {message}" if message else "")
        )
        if not ok:
            failed.append(key)
        if key in figures:
            r = load_run(runs / key)
            measured[key] = measure(r)
            modes[key] = [n for n in r.mode_names if np.any(r.mode == r.mode_names.index(n))]
        else:
            summary = open_run(runs / key).summary
            measured[key] = {"expectations": summary.get("expectations", [])}
    for fig in FIGURES:
        draw(fig, runs / fig.key, images)
    render_frame(runs / "fig7", images, out / "render")
    (out / "numbers.json").write_text(json.dumps(measured, indent=1) + "\n", encoding="utf-8")

    template = (root / "docs" / "reproduction.md").read_text(encoding="utf-8")
    blocks, values = report_parts(measured, modes)
    text = fill(template, blocks, values)
    (out / "reproduction.md").write_text(text, encoding="utf-8")
    log(f"report: {out / 'reproduction.md'}, images: {images}")
    if docs:
        (root / "docs" / "reproduction.md").write_text(text, encoding="utf-8")
        target = root / "docs" / "images"
        target.mkdir(exist_ok=True)
        for png in sorted(images.glob("*.png")):
            shutil.copyfile(png, target / png.name)
        log(f"updated {root / 'docs' / 'reproduction.md'} and {target}")
    if failed:
        log(f"expectations failed in: {', '.join(failed)}")
    return failed


def _quiet(line: str) -> None:
    """The default log: the report is the output."""


if __name__ == "__main__":
    # ``python -m fctl.reproduce``: the command line lives in fctl.cli.
    from fctl.cli.reproduce import main

    raise SystemExit(main())
