"""Planning a batch: the cartesian product, seeds, folder names, and what the command line may say."""

from __future__ import annotations

from pathlib import Path

import pytest

from fctl.batch.plan import RunSpec, parse_seeds, parse_sweeps, plan_batch
from fctl.errors import ParameterError


@pytest.fixture
def mission(tmp_path: Path) -> Path:
    path = tmp_path / "fig7.mission"
    path.write_text("parallel d0=0.8 until obstacle then serial d0=0.8\n")
    return path


def no_sweep(path: Path) -> tuple[tuple, tuple]:
    return (), ()


def test_product_runs_parameters_in_order_with_seeds_innermost(mission: Path) -> None:
    specs = plan_batch(
        [mission], parse_sweeps([("alpha_s", "0.2,0.4"), ("k", "1,2")]), (0, 1), read_sweep=no_sweep
    )
    assert [s.run_id for s in specs] == [
        f"fig7/alpha_s={a},k={k}__seed={s}"
        for a in ("0.2", "0.4")
        for k in ("1", "2")
        for s in (0, 1)
    ]
    assert specs[0].parameters == (("alpha_s", "0.2"), ("k", "1"))
    assert specs[0].mission == mission.resolve() and len({s.mission_sha256 for s in specs}) == 1


def test_folder_names_without_parameters_or_seeds(mission: Path) -> None:
    assert [s.run_id for s in plan_batch([mission], (), (3,), read_sweep=no_sweep)] == [
        "fig7/seed=3"
    ]
    assert [s.run_id for s in plan_batch([mission], (), None, read_sweep=no_sweep)] == [
        "fig7/default"
    ]
    assert [s.run_id for s in plan_batch([mission], {"k": ["1"]}, None, read_sweep=no_sweep)] == [
        "fig7/k=1"
    ]


def test_values_unsafe_in_a_path_get_distinct_readable_folders(mission: Path) -> None:
    specs = plan_batch([mission], {"world": ["a/b", "a_b", "a b"]}, (0,), read_sweep=no_sweep)
    ids = [s.run_id for s in specs]
    assert ids[1] == "fig7/world=a_b__seed=0"
    assert len(set(ids)) == 3
    assert all(i.count("/") == 1 and " " not in i for i in ids)
    assert ids[0].startswith("fig7/world=a_b__seed=0~")


def test_long_names_are_shortened_and_stay_unique(mission: Path) -> None:
    sweeps = {f"parameter_{i}": [f"{i}.{'0' * 20}1", f"{i}.{'0' * 20}2"] for i in range(6)}
    ids = [s.run_id for s in plan_batch([mission], sweeps, (0,), read_sweep=no_sweep)]
    assert len(set(ids)) == len(ids) == 64
    assert max(len(i) for i in ids) < 150


@pytest.mark.parametrize(
    ("text", "seeds"),
    [("3", (0, 1, 2)), ("2..4", (2, 3, 4)), ("5..5", (5,)), ("1,5,7", (1, 5, 7))],
    ids=["count", "range", "one", "list"],
)
def test_parse_seeds(text: str, seeds: tuple[int, ...]) -> None:
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize(
    "text",
    ["0", "-1", "4..2", "x", "1,1", "-2..3", ""],
    ids=["zero", "negative", "reversed", "word", "repeat", "negative-range", "empty"],
)
def test_bad_seeds_are_refused(text: str) -> None:
    with pytest.raises(ParameterError, match="--seeds"):
        parse_seeds(text)


@pytest.mark.parametrize(
    ("pairs", "match"),
    [
        ([("k", "1,,2")], "empty value"),
        ([("k", "1,1")], "repeated value"),
        ([("k", "1"), ("k", "2")], "given twice"),
        ([("seed", "1,2")], "cannot be swept"),
        ([("status", "x")], "cannot be swept"),
    ],
    ids=["empty", "repeat", "twice", "seed", "reserved"],
)
def test_bad_sweeps_are_refused(pairs: list[tuple[str, str]], match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        parse_sweeps(pairs)


def test_a_declared_sweep_fills_in_what_the_command_line_leaves_out(mission: Path) -> None:
    calls: list[Path] = []

    def declared(path: Path) -> tuple[tuple, tuple]:
        calls.append(path)
        return (("alpha_s", ("0.2", "0.4")),), (0, 1, 2)

    both = plan_batch([mission], (), None, read_sweep=declared)
    assert len(both) == 6 and both[-1].run_id == "fig7/alpha_s=0.4__seed=2"
    values_only = plan_batch([mission], {"k": ["1"]}, None, read_sweep=declared)
    assert [s.run_id for s in values_only] == [
        "fig7/k=1__seed=0",
        "fig7/k=1__seed=1",
        "fig7/k=1__seed=2",
    ]
    seeds_only = plan_batch([mission], (), (7,), read_sweep=declared)
    assert [s.run_id for s in seeds_only] == [
        "fig7/alpha_s=0.2__seed=7",
        "fig7/alpha_s=0.4__seed=7",
    ]
    calls.clear()
    plan_batch([mission], {"k": ["1"]}, (0,), read_sweep=declared)
    assert calls == [], "the mission need not be compiled when the command line says everything"


def test_a_mission_named_twice_runs_once_and_equal_stems_are_refused(
    mission: Path, tmp_path: Path
) -> None:
    assert (
        len(
            plan_batch(
                [mission, mission.parent / "." / mission.name], (), (0,), read_sweep=no_sweep
            )
        )
        == 1
    )
    other = tmp_path / "sub" / "fig7.mission"
    other.parent.mkdir()
    other.write_text("serial d0=0.8\n")
    with pytest.raises(ParameterError, match="share the run folder"):
        plan_batch([mission, other], (), (0,), read_sweep=no_sweep)


def test_identity_leaves_plots_out(mission: Path) -> None:
    a, b = (
        RunSpec(mission, "fig7", "0" * 64, (("k", "1"),), 0, "kinematic", 2.0, plots=p)
        for p in (True, False)
    )
    assert a.identity() == b.identity() and a.run_id == b.run_id
