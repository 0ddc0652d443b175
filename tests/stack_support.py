"""What the stacked-tick tests share: a group of runs against the same runs made alone."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest

from fctl.engine.group import SimulationGroup
from fctl.engine.simulation import Simulation
from fctl.sim import build
from fctl.sim.quiet import import_pybullet

p = import_pybullet()


def summary(path: Path) -> dict[str, object]:
    """summary.json less its wall time."""
    data = json.loads(path.read_text())
    data.pop("wall_time")
    return data


def assert_stacked_like_alone(members: Callable[[Path], list[Simulation]], tmp_path: Path, label: str) -> None:
    """``members(out)`` run alone and as one group under ``tmp_path``: the group is stacked,
    and every member's trajectory.csv, events.jsonl and scene.json are the same bytes and its
    summary the same less the wall time."""
    alone = members(tmp_path / "alone")
    for sim in alone:
        sim.run()
    group = SimulationGroup(members(tmp_path / "group"))
    outcomes = group.run()
    assert group.tick == "stacked"
    assert not any(isinstance(o, BaseException) for o in outcomes)
    assert_files_like_alone(alone, tmp_path / "group", label)


def assert_files_like_alone(alone: list[Simulation], group: Path, label: str = "") -> None:
    """Each run of ``alone`` against its namesake folder under ``group``: trajectory.csv,
    events.jsonl and scene.json the same bytes, the summary the same less the wall time."""
    for sim in alone:
        a = sim._out_dir
        assert a is not None
        b = group / a.name
        for name in ("trajectory.csv", "events.jsonl", "scene.json"):
            assert (a / name).read_bytes() == (b / name).read_bytes(), f"{label} {a.name}/{name}"
        assert summary(a / "summary.json") == summary(b / "summary.json")


class Connects:
    """The clients ``build.connect`` made while ``counting`` (a reference's are not counted),
    and those of them still connected (PyBullet reuses a closed client's id)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.made: list[int] = []
        self.live: set[int] = set()
        self.counting = False
        real, disconnect = build.connect, p.disconnect

        def counted(*args, **kwargs):  # type: ignore[no-untyped-def]
            client = real(*args, **kwargs)
            if self.counting:
                self.made.append(client)
                self.live.add(client)
            return client

        def closed(*args, **kwargs):  # type: ignore[no-untyped-def]
            self.live.discard(kwargs.get("physicsClientId", args[0] if args else 0))
            return disconnect(*args, **kwargs)

        monkeypatch.setattr(build, "connect", counted)
        monkeypatch.setattr(p, "disconnect", closed)

    def during(self, call):  # type: ignore[no-untyped-def]
        self.counting = True
        try:
            return call()
        finally:
            self.counting = False
