"""scene.json's ``links`` record (fctl.results.links): written only for a scenario with links,
read back to the same resolved values, and refused by key when damaged."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import pytest
from run_dirs import write_run

from fctl.dsl import compile_text
from fctl.engine.summary import scene_description
from fctl.errors import ConfigError
from fctl.results import open_run
from fctl.results.links import links_record, read_links
from fctl.scenario.links import Link, Links

# Link 1-2 from the shape, 2-3 with its own distance, 3-1 a bearing and distance of its own.
LINKS = Links(
    (Link(0, 1), Link(1, 2, d=1.2), Link(2, 0, d=0.9, bearing=math.pi / 2)),
    ((0.0, 0.0), (1.0, 0.0), (0.5, 0.8)),
)


def _json(value: Any) -> Any:
    return json.loads(json.dumps(value, allow_nan=False))


def test_the_record_holds_one_based_pairs_and_resolved_values() -> None:
    record = links_record(LINKS, leaderless=True)
    assert record["pairs"] == [[1, 2], [2, 3], [3, 1]]
    assert record["d"] == pytest.approx([1.0, 1.2, 0.9])
    assert record["dx"][2] == pytest.approx(0.9 * math.cos(math.pi / 2))
    assert record["shape"] == [[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]]
    assert record["leaderless"] is True


def test_the_record_reads_back_to_the_same_resolved_links() -> None:
    back = read_links({"links": _json(links_record(LINKS, False))}, 3, "scene.json")
    assert back is not None and back.leaderless is False
    assert back.links.resolved() == pytest.approx(LINKS.resolved())
    assert back.links.shape == LINKS.shape


def test_unknown_values_are_written_as_null_and_read_as_unknown() -> None:
    bare = Links((Link(0, 1, d=2.0),))
    record = _json(links_record(bare, False))
    assert record["dx"] == [None] and record["bearing"] == [None] and record["shape"] is None
    back = read_links({"links": record}, 2, "scene.json")
    assert back is not None
    (k,) = back.links.resolved()
    assert k.d == 2.0 and math.isnan(k.dx) and math.isnan(k.bearing)


def test_the_scene_has_the_record_only_when_the_scenario_has_links() -> None:
    sc = compile_text("mission m\nteam at (0, 0), (-1, 0), (-2, 0)\nserial d0=0.8\n").scenario
    assert "links" not in scene_description(sc, ["serial"])
    with_links = dataclasses.replace(sc, links=LINKS, leaderless=True)
    assert scene_description(with_links, ["serial"])["links"] == links_record(LINKS, True)


def test_a_run_directory_exposes_its_links(tmp_path: Path) -> None:
    run = write_run(tmp_path / "run", ticks=3)
    assert open_run(run).links is None
    scene = json.loads((run / "scene.json").read_text())
    (run / "scene.json").write_text(json.dumps({**scene, "links": _json(links_record(LINKS, False))}))
    found = open_run(run).links
    assert found is not None and found.links.pairs() == [(0, 1), (1, 2), (2, 0)]


def _good() -> dict[str, Any]:
    return _json(links_record(LINKS, False))


@pytest.mark.parametrize(
    ("change", "key"),
    [
        (lambda r: r.update(pairs=[[1, 4], [2, 3], [3, 1]]), "links.pairs[0]"),
        (lambda r: r.update(pairs=[[1, 1], [2, 3], [3, 1]]), "links.pairs[0]"),
        (lambda r: r.update(pairs=[[1, 2], [2, 1], [3, 1]]), "links.pairs[1]"),
        (lambda r: r.update(pairs=[[1, 2.5], [2, 3], [3, 1]]), "links.pairs[0]"),
        (lambda r: r.update(pairs="1-2"), "links.pairs"),
        (lambda r: r.update(d=[1.0, 1.2]), "links.d"),
        (lambda r: r.update(d=[1.0, -1.2, 0.9]), "links.d[1]"),
        (lambda r: r.update(dx=[1.0, "1", 0.0]), "links.dx[1]"),
        (lambda r: r.update(dy=[1e300, 0.0, 0.0]), "links.dy[0]"),
        (lambda r: r.update(shape=[[0.0, 0.0]]), "links.shape"),
        (lambda r: r.update(shape=[[0.0, 0.0], [1.0, None], [0.5, 0.8]]), "links.shape[1]"),
        (lambda r: r.update(leaderless="yes"), "links.leaderless"),
    ],
    ids=["robot", "self", "twice", "not-int", "not-list", "short", "negative-d", "text", "huge", "shape-size", "shape-null", "leaderless"],
)
def test_a_damaged_record_is_refused_by_key(change: Any, key: str) -> None:
    record = _good()
    change(record)
    with pytest.raises(ConfigError) as err:
        read_links({"links": record}, 3, "run/scene.json")
    assert err.value.key == key
