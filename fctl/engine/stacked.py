"""One tick of a group of simulations (``fctl.engine.group``).

``stepper(members)`` returns the function that advances every live member by one tick and
returns the exceptions members raised, by their position in the list it was given.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fctl.engine.simulation import Simulation

Step = Callable[[Sequence["Simulation"]], dict[int, BaseException]]


def stepper(members: Sequence[Simulation]) -> Step:
    """The tick function for ``members``."""
    return step_each


def step_each(members: Sequence[Simulation]) -> dict[int, BaseException]:
    """Each member's own tick, one after the other: the reference every other stepper matches."""
    failed: dict[int, BaseException] = {}
    for j, sim in enumerate(members):
        try:
            sim._advance(None)
        except KeyboardInterrupt:
            raise
        except Exception as err:  # noqa: BLE001 - one member's failure is its own
            failed[j] = err
    return failed
