"""Automaton drawings: DOT text, the matplotlib fallback, statistics from a run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from PIL import Image

from fctl.automaton.model import (
    And,
    Edge,
    Event,
    HybridAutomaton,
    Mode,
    Not,
    Ramp,
    Term,
)
from fctl.cli.graph import cli_graph
from fctl.graph import describe
from fctl.graph import draw as drawing
from fctl.graph.describe import ModeStats, stats_from_run, to_dot
from fctl.graph.draw import draw
from fctl.plot.style import mode_colours
from fctl.registry import get_law


def _term(behaviour: str, **params: object) -> Term:
    values = {**get_law(behaviour).defaults, **params}
    return Term(behaviour, tuple(values.items()))  # type: ignore[arg-type]


def _automaton() -> HybridAutomaton:
    return HybridAutomaton(
        modes=(
            Mode("parallel", (_term("parallel"),)),
            Mode(
                "pass",
                (_term("serial", d0=Ramp(0.8, 1.2, 5.0), k=1.0), _term("avoid")),
                min_dwell=1.0,
            ),
            Mode("done", (_term("serial"),), final=True),
        ),
        edges=(
            Edge("parallel", "pass", And((Event("obstacle", 0.5), Not(Event("lost"))))),
            Edge("pass", "parallel", Event("clear", 1.0, duration=2.0), priority=1),
            Edge("pass", "done", Event("time", 30.0, scope="leader"), label="finish"),
            Edge("pass", "pass", Event("lost")),
        ),
        initial="parallel",
    )


def _write_run(directory: Path) -> Path:
    """Two robots, logged at 0.5 s for 4 s; R2 goes parallel -> pass at 1 s, back at 3 s."""
    directory.mkdir()
    rows = [
        "t,robot,target,x,y,theta,v,omega,mode,d,beta,gamma,d_meas,beta_meas,lost,d0,beta0,obstacle"
    ]
    for k in range(9):
        t = 0.5 * k
        for rid in (1, 2):
            mode = "pass" if rid == 2 and 1.0 <= t < 3.0 else "parallel"
            rows.append(f"{t},{rid},{rid - 1},{t},{-rid},0,0.1,0,{mode},0,0,0,0,0,0,0.8,0,1.5")
    (directory / "trajectory.csv").write_text("\n".join(rows) + "\n")
    events = [
        {"t": 1.0, "robot": 2, "kind": "transition", "from": "parallel", "to": "pass"},
        {"t": 3.0, "robot": 2, "kind": "transition", "from": "pass", "to": "parallel"},
        {"t": 3.5, "robot": 2, "kind": "collision", "with": 1, "distance": 0.1},
    ]
    (directory / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events))
    (directory / "scene.json").write_text(json.dumps({"modes": ["parallel", "pass", "done"]}))
    return directory


def test_dot_nodes_edges_and_labels() -> None:
    dot = to_dot(_automaton())
    assert dot.startswith("digraph automaton {") and dot.rstrip().endswith("}")
    colours = mode_colours(["parallel", "pass", "done"])
    assert (
        f'"parallel" [shape=circle, fillcolor="{colours["parallel"]}", label="parallel\\nparallel d0=0.8 beta0=1.57"];'
        in dot
    )
    # Ramps and non-default parameters shown; defaults (avoid's k1, k2) left out; dwell and blend.
    assert (
        'label="pass\\nserial d0=0.8->1.2 over 5s beta0=0 k=1\\navoid\\nalpha_s=0.5 beta_a=0.5\\ndwell 1s"'
        in dot
    )
    assert '"done" [shape=doublecircle' in dot
    assert "__start [shape=point" in dot and '__start -> "parallel";' in dot
    assert '"parallel" -> "pass" [label="obstacle within 0.5 and not\\n(target lost)"];' in dot
    assert '"pass" -> "parallel" [label="clear of 1 for 2s [priority 1]"];' in dot
    assert '"pass" -> "done" [label="finish: leader time >= 30s"];' in dot
    assert '"pass" -> "pass" [label="target lost"];' in dot
    assert dot.count('" -> "') + dot.count("__start -> ") == 5


def test_dot_escapes_quotes() -> None:
    a = HybridAutomaton(modes=(Mode('say "hi"', (_term("serial"),)),), edges=(), initial='say "hi"')
    assert '"say \\"hi\\"" [shape=circle' in to_dot(a)


def test_stats_from_run(tmp_path: Path) -> None:
    stats = stats_from_run(_write_run(tmp_path / "run"))
    assert stats.entries == {"parallel": 3, "pass": 1}
    assert stats.edges == {("parallel", "pass"): 1, ("pass", "parallel"): 1}
    # R1 4 s parallel; R2 1 s + 1 s parallel, 2 s pass.
    assert stats.time == pytest.approx({"parallel": 6.0, "pass": 2.0})


def test_stats_overlay() -> None:
    stats = ModeStats(
        entries={"parallel": 3, "pass": 1},
        edges={("parallel", "pass"): 4},
        time={"parallel": 6.0, "pass": 2.0},
    )
    dot = to_dot(_automaton(), stats)
    assert "\\n3 entries, 6.0 robot-s (75%)" in dot
    assert "\\n0 entries, 0.0 robot-s (0%)" in dot  # done: never reached
    assert '(target lost)\\nx4", penwidth=2.61];' in dot
    assert 'clear of 1 for 2s [priority 1]\\nx0", penwidth=1.00];' in dot


def test_fallback_drawing_without_graphviz(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(drawing.shutil, "which", lambda name: None)
    written = draw(_automaton(), tmp_path / "a.png", ModeStats({}, {}, {}))
    assert written == [tmp_path / "a.dot", tmp_path / "a.png"]
    assert (tmp_path / "a.dot").read_text().startswith("digraph")
    with Image.open(tmp_path / "a.png") as im:
        assert im.format == "PNG" and im.size[0] > 200
    written = draw(_automaton(), tmp_path / "a.svg")
    assert "<svg" in (tmp_path / "a.svg").read_text()[:500]


def test_fallback_layout_is_layered() -> None:
    assert drawing.layers(_automaton()) == [["parallel"], ["pass"], ["done"]]
    fig = drawing.draw_matplotlib(_automaton())
    texts = {t.get_text() for t in fig.axes[0].texts}
    assert {"parallel", "pass", "done", "finish: leader time >= 30s"} <= texts


@pytest.mark.skipif(drawing.shutil.which("dot") is None, reason="Graphviz is not installed")
def test_graphviz_svg(tmp_path: Path) -> None:
    draw(_automaton(), tmp_path / "a.svg")
    assert "<svg" in (tmp_path / "a.svg").read_text()


def test_dot_only(tmp_path: Path) -> None:
    assert draw(_automaton(), tmp_path / "a.dot") == [tmp_path / "a.dot"]


def test_cli_graph(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(drawing.shutil, "which", lambda name: None)
    run = _write_run(tmp_path / "run")
    assert cli_graph(_automaton(), tmp_path / "g.png", run) == 0
    assert "x1" in (tmp_path / "g.dot").read_text()
    assert capsys.readouterr().out.split() == [str(tmp_path / "g.dot"), str(tmp_path / "g.png")]
    assert cli_graph(_automaton(), tmp_path / "g.jpg") == 2
    assert "unsupported image type '.jpg'" in capsys.readouterr().err
    assert cli_graph(_automaton(), tmp_path / "g.png", tmp_path / "nowhere") == 2
    err = capsys.readouterr().err
    assert "no such run directory" in err and "Traceback" not in err


FIG7 = Path(__file__).parents[1] / "data" / "missions" / "fig7.mission.txt"


def _boot_run(directory: Path) -> Path:
    """Three robots start in ``boot``; R2 and R3 switch to ``left`` at t = 0, so the first
    logged row already shows them in ``left``."""
    directory.mkdir()
    rows = [
        "t,robot,target,x,y,theta,v,omega,mode,d,beta,gamma,d_meas,beta_meas,lost,d0,beta0,obstacle"
    ]
    for k in range(5):
        for rid in (1, 2, 3):
            mode = "boot" if rid == 1 else "left"
            rows.append(f"{k},{rid},{rid - 1},0,{-rid},0,0,0,{mode},0,0,0,0,0,0,0.8,0,1.5")
    (directory / "trajectory.csv").write_text("\n".join(rows) + "\n")
    events = [
        {"t": 0.0, "robot": r, "kind": "transition", "from": "boot", "to": "left"} for r in (2, 3)
    ]
    (directory / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events))
    (directory / "scene.json").write_text(json.dumps({"modes": ["boot", "left"]}))
    return directory


def test_entries_count_the_starting_mode_when_a_switch_fires_at_t0(tmp_path: Path) -> None:
    stats = stats_from_run(_boot_run(tmp_path / "run"))
    assert stats.entries == {"boot": 3, "left": 2}
    assert stats.edges == {("boot", "left"): 2}
    # Entries into a mode never exceed its starts plus its incoming traversals.
    assert stats.entries["left"] == sum(n for (a, b), n in stats.edges.items() if b == "left")


def test_fctl_graph_says_each_guard_once_in_the_missions_units(tmp_path: Path) -> None:
    from fctl.cli import main

    mission = tmp_path / "fig7.mission"
    mission.write_text(FIG7.read_text())
    assert main(["graph", str(mission), "-o", str(tmp_path / "g.dot")]) == 0
    dot = (tmp_path / "g.dot").read_text()
    assert "beta0=80deg->0deg over 20s" in dot
    assert "beta0=1.4" not in dot and "beta0=1.57" not in dot
    assert "parallel d0=0.8 beta0=90deg" in dot  # the default, in the mission's unit
    assert "noise_beta" not in dot  # sensor settings are not mode parameters
    assert '[label="obstacle within 0.6"]' in dot
    assert '[label="for 25s"]' in dot
    for line in dot.splitlines():
        if " -> " in line and "label=" in line:
            label = line.split('label="', 1)[1].rsplit('"', 1)[0].replace("\\n", " ")
            half = len(label) // 2
            assert label[:half].strip(" :") != label[half:].strip(" :"), line


def test_fctl_graph_requires_an_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from fctl.cli import main

    mission = tmp_path / "fig7.mission"
    mission.write_text(FIG7.read_text())
    with pytest.raises(SystemExit) as exc:
        main(["graph", str(mission)])
    assert exc.value.code == 2
    assert "-o/--output" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == [mission]


def _boxes_overlap(fig) -> list[tuple[str, str]]:
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    texts = [t for t in fig.axes[0].texts if t.get_text()]
    boxes = [t.get_window_extent(renderer) for t in texts]
    clash = []
    for i in range(len(texts)):
        for j in range(i + 1, len(texts)):
            if boxes[i].overlaps(boxes[j]):
                clash.append((texts[i].get_text(), texts[j].get_text()))
    return clash


@pytest.mark.parametrize("with_stats", [False, True], ids=["plain", "stats"])
def test_fallback_labels_never_overlap(with_stats: bool) -> None:
    from fctl.dsl import compile_mission

    compiled = compile_mission(FIG7, {})
    automaton = compiled.scenario.automaton
    names = [m.name for m in automaton.modes]
    stats = (
        ModeStats(
            entries={n: 4 for n in names},
            edges={(e.source, e.target): 4 for e in automaton.edges},
            time={n: 100.0 for n in names},
        )
        if with_stats
        else None
    )
    fig = drawing.draw_matplotlib(automaton, stats, describe.written_values(compiled.mission))
    assert _boxes_overlap(fig) == []
    texts = {t.get_text() for t in fig.axes[0].texts}
    assert any("80deg->0deg" in t for t in texts)
    # Every label inside the figure.
    renderer = fig.canvas.get_renderer()
    for t in fig.axes[0].texts:
        box = t.get_window_extent(renderer)
        assert box.x0 >= 0 and box.y0 >= 0, t.get_text()
        assert box.x1 <= fig.bbox.width and box.y1 <= fig.bbox.height, t.get_text()


def test_fallback_overlap_is_detected_by_the_check() -> None:
    # The check itself can fail: two texts at one point overlap.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.text(0.5, 0.5, "one")
    ax.text(0.5, 0.5, "two")
    assert _boxes_overlap(fig) == [("one", "two")]
