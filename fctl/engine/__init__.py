"""The simulation engine: ``Simulation`` (reset / step / close), the pure tick kernel, the
physics backend protocol (PyBullet's is ``fctl.sim.backend``) and the observers that record a run.

Layers, one way: ``Simulation`` drives ``TickKernel`` (numpy only) and a ``Backend``
(PyBullet); observers (run-directory writer, recorder, progress, GUI) watch the ticks.
"""

from fctl.engine.backend import Backend
from fctl.engine.kernel import TickKernel, UserCodeError
from fctl.engine.observation import Observation
from fctl.engine.observers import Frame, Observer
from fctl.engine.results import Interrupted, Results
from fctl.engine.simulation import Simulation

__all__ = [
    "Backend",
    "Frame",
    "Interrupted",
    "Observation",
    "Observer",
    "Results",
    "Simulation",
    "TickKernel",
    "UserCodeError",
]
