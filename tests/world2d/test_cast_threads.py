"""A large native cast shared out to threads (``fctl.world2d.threads``): the chunks cover every
ray once, and the hits are the bits of one call."""

from __future__ import annotations

import numpy as np
import pytest
from world2d_support import mixed_sample

from fctl.world2d import threads
from fctl.world2d import world as world2d
from fctl.world2d.world import World2D


@pytest.mark.parametrize("total, least, count", [(10, 4, 2), (9, 4, 4), (3, 4, 2), (0, 4, 2), (100, 1, 3)])
def test_the_chunks_cover_every_item_once_in_order(total: int, least: int, count: int, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("FCTL_CAST_THREADS", str(count))
    parts = threads.chunks(total, least)
    assert parts[0][0] == 0 and parts[-1][1] == total
    assert all(a[1] == b[0] for a, b in zip(parts, parts[1:], strict=False))
    assert len(parts) <= count and (len(parts) == 1 or all(b - a >= least for a, b in parts))


@pytest.mark.parametrize("value, expected", [("3", 3), ("0", 1), ("many", 1), ("99", threads.MAX_THREADS)])
def test_the_thread_count_comes_from_the_environment(value: str, expected: int, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("FCTL_CAST_THREADS", value)
    assert threads.count() == expected


def test_a_cast_shared_by_threads_gives_the_bits_of_one_call(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("numba")
    sample = mixed_sample(80, 6000, np.random.default_rng(11))
    shared = []
    run = threads.run
    monkeypatch.setattr(threads, "run", lambda fn, first, rest: (shared.append(len(rest) + 1), run(fn, first, rest)))
    out = []
    for count in ("1", "3"):
        monkeypatch.setenv("FCTL_CAST_THREADS", count)
        monkeypatch.setattr(world2d, "SHARED_FROM", 500)  # so that this sample is shared out
        w = World2D(sample.world, sample.robots, kernel="numba")
        w.place(sample.poses)
        out.append(w.cast(sample.starts, sample.ends))
    assert shared and set(shared) == {3}  # only the three-thread cast was shared, in three chunks
    assert (out[0][1] >= 0).sum() > 100
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])
