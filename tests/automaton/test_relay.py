"""Team events relayed hop by hop (fctl.automaton.relay), against the all-pairs definition, and
in memory that grows neither with the team squared nor with the run (issue 13, defect 24)."""

from __future__ import annotations

import json
import tracemalloc

import numpy as np
import pytest

from fctl.automaton.relay import LeaderRelay, TreeRelay
from fctl.automaton.step import hop_matrix, tree_depth


def _random_tree(rng: np.random.Generator, n: int) -> tuple[int, ...]:
    return (-1, *(int(rng.integers(0, i)) for i in range(1, n)))


def _all_pairs(history: list[np.ndarray], lag: np.ndarray) -> np.ndarray:
    # The definition: robot i sees robot j's value of lag[i, j] ticks ago (tick 0's before it).
    hist = np.stack(history[::-1])  # row h: h ticks ago
    lag = np.minimum(lag, len(hist) - 1)
    return hist[lag, np.arange(lag.shape[1])[None, :]].any(axis=1)


@pytest.mark.parametrize("k", [1, 2, 5])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tree_relay_matches_the_all_pairs_definition(seed, k):
    rng = np.random.default_rng(seed)
    targets = _random_tree(rng, 12)
    lag = hop_matrix(targets) * k
    relay = TreeRelay(targets, k)
    history: list[np.ndarray] = []
    for _ in range(80):
        own = rng.random(12) < 0.08
        history.append(own)
        assert np.array_equal(relay.push(own), _all_pairs(history, lag))


@pytest.mark.parametrize("seed", [0, 3])
def test_leader_relay_matches_the_history_definition(seed):
    rng = np.random.default_rng(seed)
    targets = _random_tree(rng, 9)
    lags = tree_depth(targets) * 3
    relay = LeaderRelay(lags)
    leader: list[bool] = []
    for _ in range(60):
        own = rng.random(9) < 0.3
        leader.append(bool(own[0]))
        want = np.array([leader[max(len(leader) - 1 - int(g), 0)] for g in lags])
        assert np.array_equal(relay.push(own), want)


def test_a_lag_longer_than_the_run_keeps_only_the_changes():
    relay = LeaderRelay(np.array([0, 10**9]))
    for tick in range(5000):
        relay.push(np.array([tick % 1000 == 0, False]))
    # 5 pulses: 10 changes (and the first value), not 5000 ticks of history.
    assert len(relay.ticks) <= 11


def test_six_thousand_robots_need_no_table_of_pairs():
    targets = (-1, *range(5999))  # a column: 6000 robots, up to 5999 hops apart
    tracemalloc.start()
    relay = TreeRelay(targets, 4)
    for _ in range(10):
        relay.push(np.zeros(6000, dtype=bool))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 20e6, peak  # the (N, N) int64 hop table alone was 288 MB


ANY_EVENT = """\
world "post.yaml"
robot ideal
dynamics kinematic
team 4 column spacing=0.8
leader v=0.5 omega=0
duration 3.5s
hop delay 0.25s
mode cruise: serial d0=0.8
mode hold: serial d0=0.8 k=0.2
cruise -> hold when any obstacle within 1.3
"""


def test_an_any_event_reaches_each_robot_one_hop_delay_per_hop(tmp_path, capsys):
    # The leader drives at a post and sees it about 2.1 s in; each follower learns of it one hop
    # delay per hop later, long before its own sensor would (0.8 m further back: 1.6 s later).
    from fctl.cli import main

    (tmp_path / "post.yaml").write_text(
        "name: post\ncylinders:\n  - {center: [2.0, 0.0], radius: 0.1, height: 0.5}\n"
    )
    mission = tmp_path / "any.mission"
    mission.write_text(ANY_EVENT)
    out = tmp_path / "o"
    code = main(["run", str(mission), "--out", str(out), "--no-plots", "--quiet"])
    assert code == 0, capsys.readouterr().err
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    switched = {e["robot"]: e["t"] for e in events if e["kind"] == "transition"}
    assert sorted(switched) == [1, 2, 3, 4]
    assert 0.5 < switched[1] < 2.6
    for robot in (2, 3, 4):
        assert switched[robot] - switched[1] == pytest.approx((robot - 1) * 0.25, abs=1e-9)
