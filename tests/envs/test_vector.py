"""``FormationVectorEnv``: Gymnasium's vector contract, checked against Gymnasium's own
``SyncVectorEnv`` over ``FormationEnv`` (the reference for autoreset and infos), seeded
determinism, and members that reproduce ``fctl run`` bit for bit."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402
from gymnasium.wrappers.vector import RecordEpisodeStatistics  # noqa: E402
from vector_support import SHORT, same  # noqa: E402

import fctl  # noqa: E402
from fctl.envs import FormationEnv, FormationVectorEnv  # noqa: E402
from fctl.errors import FctlError, ParameterError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
FIG5 = ROOT / "missions" / "paper" / "fig5_serial.mission"
ARRAYS = ("poses", "v", "omega", "d", "beta", "gamma", "d_meas", "beta_meas", "lost", "mode", "d0", "beta0")


@pytest.mark.parametrize("mode", list(AutoresetMode), ids=lambda m: m.value)
def test_matches_gymnasiums_sync_vector_env_step_for_step(serial_mission: Path, mode: AutoresetMode) -> None:
    # The same members through Gymnasium's reference vectoriser: observations, rewards, flags and
    # infos (masks, final_obs / final_info) agree exactly, across autoresets.
    m = 3
    ours = FormationVectorEnv(serial_mission, num_envs=m, robot=3, config=SHORT, autoreset_mode=mode)
    ref = SyncVectorEnv([lambda: FormationEnv(serial_mission, robot=3, config=SHORT)] * m, autoreset_mode=mode)
    assert ours.metadata["autoreset_mode"] is mode is ref.metadata["autoreset_mode"]
    assert same(ours.reset(seed=4), ref.reset(seed=4))
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(24):
        actions = rng.uniform(-0.6, 0.6, (m, 2))  # beyond the limits at times: saturated alike
        got, want = ours.step(actions), ref.step(actions)
        assert same(got, want)
        done = got[2] | got[3]
        ended += int(done.sum())
        if mode is AutoresetMode.DISABLED and done.any():
            assert same(ours.reset(options={"reset_mask": done}), ref.reset(options={"reset_mask": done.copy()}))
    assert ended == 3 * m  # steps 7, 14 and 21 (NEXT_STEP: 7, 15, 23) end every member
    ours.close()
    ref.close()


def test_spaces_shapes_and_dtypes(serial_mission: Path) -> None:
    env = FormationVectorEnv(serial_mission, num_envs=4, config=SHORT)
    single = FormationEnv(serial_mission, config=SHORT)
    assert env.single_observation_space == single.observation_space
    assert env.single_action_space == single.action_space
    assert env.observation_space.shape == (4, len(single.columns)) and env.observation_space.dtype == np.float32
    assert env.action_space.shape == (4, 2) and env.action_space.dtype == np.float64
    assert env.columns == single.columns and env.num_envs == 4
    obs, info = env.reset(seed=0)
    keys = {"t", "tick", "mode", "proposed", "error", "collisions"}
    assert obs in env.observation_space and set(info) == keys | {f"_{k}" for k in keys}
    assert all(info[f"_{k}"].tolist() == [True] * 4 for k in keys)  # every member has every key
    assert info["mode"].dtype == object and info["proposed"].shape == (4, 2)
    env.action_space.seed(1)
    for _ in range(10):
        obs, reward, term, trunc, info = env.step(env.action_space.sample())
        assert obs in env.observation_space
        assert reward.dtype == np.float64 and reward.shape == (4,)
        assert term.dtype == trunc.dtype == np.bool_ and term.shape == trunc.shape == (4,)
    env.close()


def test_next_step_autoreset_restarts_with_the_next_seed(serial_mission: Path) -> None:
    env = FormationVectorEnv(serial_mission, num_envs=2, config=SHORT)
    first, _ = env.reset(seed=20)
    zeros = np.zeros((2, 2))
    flags = [env.step(zeros)[2:4] for _ in range(7)]
    assert [bool(t.any()) for _, t in flags] == [False] * 6 + [True]
    assert all(r is not None and len(r.t) == 8 for r in env.results)  # seven steps and the last tick
    # The step after the ending resets: the action is ignored, reward 0, no flag.
    obs, reward, term, trunc, info = env.step(np.full((2, 2), 0.3))
    assert reward.tolist() == [0.0, 0.0] and not term.any() and not trunc.any()
    assert info["tick"].tolist() == [0, 0]
    # Each member's next seed is its generator's draw, as FormationEnv's unseeded reset.
    for k in range(2):
        single = FormationEnv(serial_mission, config=SHORT)
        assert same(single.reset(seed=20 + k)[0], first[k])
        assert same(single.reset()[0], obs[k])


def test_seeded_determinism_bit_for_bit(serial_mission: Path) -> None:
    def trace(seed: Any, **kw: Any) -> list[Any]:
        env = FormationVectorEnv(serial_mission, config=SHORT, **kw)
        env.action_space.seed(5)
        out: list[Any] = [env.reset(seed=seed)]
        out += [env.step(env.action_space.sample()) for _ in range(30)]
        env.close()
        return out

    first = trace(8, num_envs=3)
    assert same(first, trace(8, num_envs=3))
    # A list of seeds is the same as s, s + 1, s + 2; constructor seeds are unseeded resets'.
    assert same(first, trace([8, 9, 10], num_envs=3))
    assert same(first, trace(None, seeds=[8, 9, 10]))
    other = trace(9, num_envs=3)
    assert not same(first[0][0], other[0][0])  # noisy sensors: another seed, other readings
    # Members differ from each other too (seeds 8, 9, 10), and unseeded copies do by default.
    assert not np.array_equal(first[0][0][0], first[0][0][1])
    unseeded = trace(None, num_envs=2)
    assert not np.array_equal(unseeded[0][0][0], unseeded[0][0][1])


def _proposal_run(env: FormationVectorEnv, seed: int) -> None:
    """Feed every member the automaton's own proposals until each has ended once."""
    _, info = env.reset(seed=seed)
    ended = np.zeros(env.num_envs, dtype=bool)
    while not ended.all():
        _, _, term, trunc, info = env.step(info["proposed"])
        ended |= term | trunc


def _assert_byte_identical(got: fctl.engine.Results | None, want: fctl.engine.Results) -> None:
    assert got is not None
    for name in ARRAYS:
        a, b = getattr(got, name), getattr(want, name)
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), name
    assert got.events == want.events


# The native world with the fan seeing the team's robots: the members' rays are cast in one
# world of every member's robots (Native2DBackend.cast_stack), each seeing its own only.
NATIVE = {"dynamics": "kinematic", "simulator": "native", "obstacle.ignore_robots": "false", "obstacle.noise": "0.01"}


@pytest.mark.parametrize("settings", [{"dynamics": "kinematic"}, {"dynamics": "physics"}, NATIVE], ids=["kinematic", "physics", "native"])
def test_members_on_the_proposals_reproduce_fctl_run_of_fig5(settings: dict[str, str]) -> None:
    # Fig. 5, 2 s: member k is `fctl run fig5_serial.mission --seed 3+k --set duration=2s`.
    overrides = {"duration": "2s", **settings}
    env = FormationVectorEnv(FIG5, num_envs=2, robot=2, overrides=overrides)
    _proposal_run(env, seed=3)
    assert env.tick == ("stacked" if settings["dynamics"] == "kinematic" else "each (physics dynamics)")
    for k in range(2):
        plain = fctl.simulate(fctl.compile(FIG5, {**overrides, "seed": str(3 + k)}).scenario)
        _assert_byte_identical(env.results[k], plain)
    env.close()


def test_per_member_overrides_are_each_members_mission(serial_mission: Path) -> None:
    overrides = [{"seed": "1"}, {"seed": "2", "serial.k": "0.9"}]
    env = FormationVectorEnv(serial_mission, robot=3, overrides=overrides, seeds=[1, 2])
    assert env.num_envs == 2
    _proposal_run(env, seed=None)  # unseeded: the members' own seeds
    for k, o in enumerate(overrides):
        _assert_byte_identical(env.results[k], fctl.simulate(fctl.compile(serial_mission, o).scenario))
    assert not np.array_equal(env.results[0].poses, env.results[1].poses)


def test_gymnasiums_episode_statistics_wrapper_reads_the_episodes(serial_mission: Path) -> None:
    env = RecordEpisodeStatistics(FormationVectorEnv(serial_mission, num_envs=2, config=SHORT))
    env.reset(seed=0)
    lengths = []
    for _ in range(16):
        *_, info = env.step(np.zeros((2, 2)))
        if "episode" in info:
            lengths += info["episode"]["l"][info["_episode"]].tolist()
    assert lengths == [7, 7, 7, 7]  # two episodes per member, the autoreset step not counted
    env.close()


def test_bad_arguments_are_parameter_errors(serial_mission: Path, write_mission) -> None:
    with pytest.raises(ParameterError, match="num_envs"):
        FormationVectorEnv(serial_mission, num_envs=3, seeds=[1, 2])
    with pytest.raises(ParameterError, match="num_envs"):
        FormationVectorEnv(serial_mission, num_envs=0)
    with pytest.raises(ParameterError, match="autoreset_mode"):
        FormationVectorEnv(serial_mission, autoreset_mode="Sometimes")
    with pytest.raises(ParameterError, match="seeds"):
        FormationVectorEnv(serial_mission, seeds=7)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="member 1 observes other columns"):
        FormationVectorEnv(serial_mission, overrides=[{}, {"obstacle.rays": "4"}])
    env = FormationVectorEnv(serial_mission, num_envs=2, config=SHORT, autoreset_mode="Disabled")
    with pytest.raises(FctlError, match="reset"):
        env.step(np.zeros((2, 2)))
    env.reset(seed=0)
    with pytest.raises(ParameterError, match=r"shape \(2, 2\)"):
        env.step(np.zeros(2))
    with pytest.raises(ParameterError, match="seed"):
        env.reset(seed=[1, 2, 3])
    with pytest.raises(ParameterError, match="reset_mask"):
        env.reset(options={"reset_mask": np.zeros(2, dtype=bool)})
    for _ in range(7):
        env.step(np.zeros((2, 2)))
    with pytest.raises(FctlError, match=r"members \[0, 1\] have ended"):
        env.step(np.zeros((2, 2)))
    env.close()


def test_a_stacked_step_refuses_bad_actions_as_the_member_alone_does(serial_mission: Path) -> None:
    # The stacked step checks the actions' array at once; a bad one is refused with the error
    # the member's own environment gives, and nothing is stepped.
    env = FormationVectorEnv(serial_mission, num_envs=3, config=SHORT)
    single = FormationEnv(serial_mission, config=SHORT)
    env.reset(seed=0)
    single.reset(seed=1)
    env.step(np.zeros((3, 2)))
    assert env.tick == "stacked"
    nan = np.zeros((3, 2))
    nan[1, 0] = np.nan
    for bad in (nan, np.full((3, 2), "x"), np.ones((3, 2), dtype=bool)):
        with pytest.raises(ParameterError) as got:
            env.step(bad)
        with pytest.raises(ParameterError) as want:
            single.step(bad[1])
        assert str(got.value) == str(want.value) and "robot 2" in str(got.value)
    info = env.step(np.zeros((3, 2)))[4]
    assert info["tick"].tolist() == [2, 2, 2] and env.tick == "stacked"
    env.close()


def test_members_in_lockstep_step_as_one_stacked_tick_and_leave_it_when_reset_alone(serial_mission: Path) -> None:
    # The kinematic members step as one engine tick; a member reset on its own mid-episode
    # leaves the group (the others go on stacked, it goes on alone), and every value stays
    # that of Gymnasium's own vectoriser over single environments.
    m, mode = 4, AutoresetMode.DISABLED
    ours = FormationVectorEnv(serial_mission, num_envs=m, robot=3, config=SHORT, autoreset_mode=mode)
    ref = SyncVectorEnv([lambda: FormationEnv(serial_mission, robot=3, config=SHORT)] * m, autoreset_mode=mode)
    assert ours.tick == "each (not stepped yet)"
    assert same(ours.reset(seed=9), ref.reset(seed=9))
    rng = np.random.default_rng(1)
    for step in range(20):
        actions = rng.uniform(-0.3, 0.3, (m, 2))
        got, want = ours.step(actions), ref.step(actions)
        assert same(got, want), step
        if step == 0:
            assert ours.tick == "stacked"
        if step == 2:  # member 1 starts over while the others are mid-episode
            mask = np.array([False, True, False, False])
            assert same(ours.reset(options={"reset_mask": mask}), ref.reset(options={"reset_mask": mask.copy()}))
        done = got[2] | got[3]
        if done.any():
            assert same(ours.reset(options={"reset_mask": done}), ref.reset(options={"reset_mask": done.copy()}))
    ours.close()
    ref.close()


def test_members_that_cannot_share_a_tick_say_why(serial_mission: Path) -> None:
    env = FormationVectorEnv(serial_mission, num_envs=2, robot=3, config=SHORT, overrides={"dynamics": "physics"})
    env.reset(seed=0)
    env.step(np.zeros((2, 2)))
    assert env.tick == "each (physics dynamics)"
    env.close()


def test_a_stacked_episode_closed_midway_ends_each_member_as_alone(serial_mission: Path) -> None:
    # close() in the middle of a stacked episode: each member's results (complete: false, the
    # current tick recorded as its last) are those of the same episode closed alone.
    ours = FormationVectorEnv(serial_mission, num_envs=3, robot=3)
    alone = [FormationEnv(serial_mission, robot=3) for _ in range(3)]
    ours.reset(seed=2)
    for k, env in enumerate(alone):
        env.reset(seed=2 + k)
    rng = np.random.default_rng(3)
    for _ in range(5):
        actions = rng.uniform(-0.3, 0.3, (3, 2))
        ours.step(actions)
        for k, env in enumerate(alone):
            env.step(actions[k])
    assert ours.tick == "stacked"
    ours.close()
    for k, env in enumerate(alone):
        env.close()
        got, want = ours.results[k], env.results
        assert got is not None and want is not None
        assert got.summary["complete"] is False
        for name in ARRAYS:
            assert same(getattr(got, name), getattr(want, name)), (k, name)
        assert got.summary == {**want.summary, "wall_time": got.summary["wall_time"]}
