"""What a seed is, in one place: ``fctl run --seed``, a mission's ``seed``, ``--seeds`` and
``Simulation.reset(seed=)`` all take the same values.

Seeds are whole numbers from 0 to 2^32 - 1. numpy's ``SeedSequence`` takes any non-negative
integer, but the docs promise this range and a batch's run names and results.csv carry it.
"""

from __future__ import annotations

import numbers
import operator
from typing import TYPE_CHECKING, Any, cast

from fctl.errors import ParameterError

if TYPE_CHECKING:
    import numpy as np

MAX_SEED = 2**32 - 1
SEED_RULE = "a whole number from 0 to 2^32 - 1"


def check_seed(value: object, name: str = "seed") -> int:
    """``value`` as a seed, or a ``ParameterError`` naming ``name``.

    Python and numpy integers are accepted; bools, floats (even 7.0) and strings are not:
    the command line's ``--seed`` reads only whole-number text, so neither does the API.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(name, f"must be {SEED_RULE}, got {value!r} ({type(value).__name__})")
    seed = operator.index(value)
    if not 0 <= seed <= MAX_SEED:
        raise ParameterError(name, f"must be {SEED_RULE}, got {seed}")
    return seed


def seed_argument(text: str) -> int:
    """argparse ``type=`` for ``--seed``: whole-number text within the seed range."""
    import argparse

    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed is {SEED_RULE}, got {text!r}") from None
    try:
        return check_seed(value)
    except ParameterError:
        raise argparse.ArgumentTypeError(f"a seed is {SEED_RULE}, got {text!r}") from None


class _LazyStream:
    """``np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))``, made on first use.

    Importing numpy.random costs ~10 ms, a few percent of a short run, and a run without noise
    never draws: the generator (and the import) waits for the first attribute asked of it. The
    stream is the same either way: SeedSequence(seed).spawn(k)'s i-th child is
    SeedSequence(seed, spawn_key=(i,)).
    """

    __slots__ = ("_seed", "_key", "_generator", "__dict__")

    def __init__(self, seed: int, key: tuple[int, ...]) -> None:
        self._seed, self._key = seed, key
        self._generator: Any = None

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):  # copy and pickle probe dunders, and a bare instance has no slots yet
            raise AttributeError(name)
        if self._generator is None:
            import numpy as np

            self._generator = np.random.default_rng(np.random.SeedSequence(self._seed, spawn_key=self._key))
        value = getattr(self._generator, name)
        if callable(value):  # later calls find the generator's method without this detour
            self.__dict__[name] = value
        return value


def stream(seed: int, key: tuple[int, ...]) -> np.random.Generator:
    """The random stream of ``seed`` with spawn key ``key``, its generator made on first use."""
    return cast("np.random.Generator", _LazyStream(seed, key))
