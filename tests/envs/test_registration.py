"""``fctl/Formation-v0`` through ``gymnasium.make`` and ``gymnasium.make_vec`` (lazy string entry
points), Gymnasium's ``check_env`` on what ``make`` builds, and fctl without the rl extra."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.vector import SyncVectorEnv  # noqa: E402
from vector_support import same  # noqa: E402

from fctl.envs import ENV_ID, EnvConfig, FormationEnv, FormationVectorEnv  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
# check_env's advice that does not fit these envs (test_api.py says why).
EXPECTED_WARNINGS = ("normalized space", "minimum value is -infinity", "maximum value is infinity")


def test_make_builds_the_env_and_passes_check_env(serial_mission: Path) -> None:
    env = gymnasium.make(ENV_ID, mission=serial_mission, robot=3, config=EnvConfig(neighbours=1))
    assert ENV_ID == "fctl/Formation-v0" and env.spec is not None and env.spec.id == ENV_ID
    assert isinstance(env.unwrapped, FormationEnv) and env.spec.max_episode_steps is None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught if not any(e in str(w.message) for e in EXPECTED_WARNINGS)] == []
    env.close()


def test_make_vec_builds_the_vector_env(serial_mission: Path) -> None:
    kwargs = {"mission": serial_mission, "robot": 2, "config": EnvConfig(max_ticks=5)}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # make_vec warns about a missing autoreset_mode
        envs = gymnasium.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", **kwargs)
    assert isinstance(envs, FormationVectorEnv) and envs.num_envs == 3
    assert envs.spec is not None and envs.spec.id == ENV_ID and envs.spec.kwargs["num_envs"] == 3
    # The same members as Gymnasium's own vectoriser of the registered single env.
    sync = gymnasium.make_vec(ENV_ID, num_envs=3, vectorization_mode="sync", **kwargs)
    assert isinstance(sync, SyncVectorEnv)
    assert same(envs.reset(seed=2)[0], sync.reset(seed=2)[0])
    actions = np.tile([0.2, 0.1], (3, 1))
    for _ in range(6):
        assert same(envs.step(actions)[:4], sync.step(actions)[:4])
    envs.close()
    sync.close()


def _python(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)


def test_the_module_prefix_registers_without_an_import(serial_mission: Path) -> None:
    # Gymnasium 1.x scans no plug-in entry points: "fctl.envs:" imports the registering module.
    code = (
        "import gymnasium\n"
        "assert 'fctl/Formation-v0' not in gymnasium.registry\n"
        f"env = gymnasium.make('fctl.envs:fctl/Formation-v0', mission={str(serial_mission)!r})\n"
        "print(type(env.unwrapped).__name__, env.reset(seed=0)[0].shape)\n"
    )
    done = _python(code)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["FormationEnv", "(16,)"]


def test_fctl_imports_and_runs_without_gymnasium(serial_mission: Path) -> None:
    code = (
        "import sys\n"
        "sys.modules['gymnasium'] = sys.modules['pettingzoo'] = None\n"  # as if uninstalled
        "import fctl\n"
        f"res = fctl.simulate(fctl.compile({str(serial_mission)!r}).scenario)\n"
        "print(len(res.t))\n"
        "try:\n"
        "    import fctl.envs\n"
        "except ImportError as err:\n"
        "    print('rl' in str(err))\n"
    )
    done = _python(code)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["61", "True"]
