"""Automaton drawings: DOT text, the matplotlib fallback, statistics from a run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from PIL import Image

from fctl import graph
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
from fctl.graph import ModeStats, cli_graph, draw, stats_from_run, to_dot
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
    monkeypatch.setattr(graph.shutil, "which", lambda name: None)
    written = draw(_automaton(), tmp_path / "a.png", ModeStats({}, {}, {}))
    assert written == [tmp_path / "a.dot", tmp_path / "a.png"]
    assert (tmp_path / "a.dot").read_text().startswith("digraph")
    with Image.open(tmp_path / "a.png") as im:
        assert im.format == "PNG" and im.size[0] > 200
    written = draw(_automaton(), tmp_path / "a.svg")
    assert "<svg" in (tmp_path / "a.svg").read_text()[:500]


def test_fallback_layout_is_layered() -> None:
    assert graph.layers(_automaton()) == [["parallel"], ["pass"], ["done"]]
    fig = graph.draw_matplotlib(_automaton())
    texts = {t.get_text() for t in fig.axes[0].texts}
    assert {"parallel", "pass", "done", "finish: leader time >= 30s"} <= texts


@pytest.mark.skipif(graph.shutil.which("dot") is None, reason="Graphviz is not installed")
def test_graphviz_svg(tmp_path: Path) -> None:
    draw(_automaton(), tmp_path / "a.svg")
    assert "<svg" in (tmp_path / "a.svg").read_text()


def test_dot_only(tmp_path: Path) -> None:
    assert draw(_automaton(), tmp_path / "a.dot") == [tmp_path / "a.dot"]


def test_cli_graph(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(graph.shutil, "which", lambda name: None)
    run = _write_run(tmp_path / "run")
    assert cli_graph(_automaton(), tmp_path / "g.png", run) == 0
    assert "x1" in (tmp_path / "g.dot").read_text()
    assert capsys.readouterr().out.split() == [str(tmp_path / "g.dot"), str(tmp_path / "g.png")]
    assert cli_graph(_automaton(), tmp_path / "g.jpg") == 2
    assert "unsupported image type '.jpg'" in capsys.readouterr().err
    assert cli_graph(_automaton(), tmp_path / "g.png", tmp_path / "nowhere") == 2
    err = capsys.readouterr().err
    assert "no such run directory" in err and "Traceback" not in err
