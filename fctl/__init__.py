"""fctl: multi-robot formation control under sensor limits, after the serial/parallel tracking
laws, obstacle avoidance and regularised automaton of ``../shared/paper``.

Public API (importing ``fctl`` loads neither PyBullet nor matplotlib)::

    import fctl
    mission = fctl.parse(text, "my.mission")        # text -> AST
    compiled = fctl.compile("missions/x.mission")   # file -> Scenario + expectations
    results = fctl.simulate(compiled.scenario)      # arrays of poses, commands, measurements

    sim = fctl.Simulation.from_mission("missions/x.mission", seed=1)   # step by step
    obs = sim.reset()
    while not sim.done:
        obs = sim.step()            # or sim.step({2: (v, omega)}) to drive robot 2 yourself
    results = sim.close()
"""

from __future__ import annotations

__version__ = "0.1.0"

# Nothing is imported at run time (not even typing): this package is the first of fctl's code
# that ``python -m fctl`` and the ``fctl`` script run, before ``fctl.entry`` can replace
# Python's SIGINT handler, and a Ctrl-C landing in a slow import here printed a traceback.
TYPE_CHECKING = False
if TYPE_CHECKING:
    from pathlib import Path
    from typing import Any

    from fctl.engine import Simulation
    from fctl.engine.results import Results
    from fctl.scenario.spec import Scenario


def parse(text: str, path: str = "<mission>", *, user_code: bool = True) -> Any:
    """Parse mission text into its syntax tree (``fctl.dsl.ast.Mission``).

    A ``use`` in the text runs its Python (relative to ``path``'s folder, else the current
    one); ``user_code=False`` (or ``FCTL_NO_USER_CODE=1``) makes it an error instead.
    """
    from fctl.dsl import parse_mission
    from fctl.dsl.uses import user_code_policy

    with user_code_policy(user_code):
        return parse_mission(text, path)


def compile(path: Path | str, overrides: dict[str, str] | None = None, *, user_code: bool = True) -> Any:  # noqa: A001
    """Compile a mission file into a ``CompiledMission`` (scenario, expectations, sweep);
    ``user_code`` as for ``parse``."""
    from pathlib import Path as _Path

    from fctl.dsl import compile_mission
    from fctl.dsl.uses import user_code_policy

    with user_code_policy(user_code):
        return compile_mission(_Path(path), overrides or {})


def simulate(scenario: Scenario, out_dir: Path | None = None, keep_arrays: bool = True) -> Results:
    """Run a scenario; with ``out_dir`` also write the run directory."""
    from fctl.sim.loop import simulate as _simulate

    return _simulate(scenario, out_dir=out_dir, keep_arrays=keep_arrays)


def __getattr__(name: str) -> Any:
    # Simulation loads numpy and the engine only when it is used.
    if name == "Simulation":
        from fctl.engine import Simulation

        return Simulation
    raise AttributeError(f"module 'fctl' has no attribute {name!r}")


__all__ = ["Simulation", "__version__", "compile", "parse", "simulate"]
