"""What a seed is, in one place: ``fctl run --seed``, a mission's ``seed``, ``--seeds`` and
``Simulation.reset(seed=)`` all take the same values.

Seeds are whole numbers from 0 to 2^32 - 1. numpy's ``SeedSequence`` takes any non-negative
integer, but the docs promise this range and a batch's run names and results.csv carry it.
"""

from __future__ import annotations

import numbers
import operator

from fctl.errors import ParameterError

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
