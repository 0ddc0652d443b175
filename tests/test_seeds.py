"""fctl.seeds: a run's random streams, made on first use, are the seed's spawned children."""

from __future__ import annotations

import copy
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fctl.seeds import _LazyStream, stream

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("seed", [0, 7, 2**32 - 1])
def test_a_stream_draws_what_the_spawned_child_draws(seed: int) -> None:
    children = np.random.SeedSequence(seed).spawn(3)
    for i, child in enumerate(children):
        lazy, eager = stream(seed, (i,)), np.random.default_rng(child)
        np.testing.assert_array_equal(lazy.normal(0.0, 1.0, (4, 3)), eager.normal(0.0, 1.0, (4, 3)))
        np.testing.assert_array_equal(lazy.random(5), eager.random(5))  # and goes on as it does
        assert lazy.normal is lazy.normal  # the generator's method, found without the detour


def test_a_stream_copies_and_pickles_as_the_stream_it_is() -> None:
    fresh = stream(3, (1,))
    used = stream(3, (1,))
    used.random(2)
    for s in (fresh, used):
        for other in (copy.deepcopy(s), pickle.loads(pickle.dumps(s))):
            np.testing.assert_array_equal(other.random(3), copy.deepcopy(s).random(3))
    bare = _LazyStream.__new__(_LazyStream)  # as unpickling makes it, before its state is set
    with pytest.raises(AttributeError):
        bare.normal  # noqa: B018 - an attribute error, not a recursion


def test_a_run_without_noise_never_imports_numpy_random() -> None:
    # numpy.random's import is ~10 ms, a few percent of a short run: only a draw pays it.
    code = (
        "import sys; from fctl.engine import Simulation; "
        "Simulation.from_mission(sys.argv[1], {'duration': '1s', 'dynamics': 'kinematic'}).run(); "
        "print('numpy.random' in sys.modules)"
    )
    mission = str(ROOT / "missions" / "paper" / "fig5_serial.mission")
    done = subprocess.run([sys.executable, "-c", code, mission], capture_output=True, text=True, check=True, cwd=ROOT)
    assert done.stdout.split()[-1] == "False"
