"""The Gymnasium environments: API conformance, episodes, ids, illegal actions, other families."""

import sys
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.envs.registration import registry
from gymnasium.utils.env_checker import check_env
from ramp_family import FAMILY as RAMP

import puzzles.gym
from puzzles.families import FAMILIES, get_family, register_family
from puzzles.gym import PuzzleEnv, env_id, env_name, register_family_envs

SOLVES_BASIC = (0, (90 / 600, 400 / 600))  # obj1 at (90, 400): solved at 7.1 s
MISSES_BASIC = (0, (550 / 600, 550 / 600))  # obj1 up in the corner: legal, touches nothing
ILLEGAL_IN_BASIC = (0, (300 / 600, 5 / 600))  # obj1 inside the ground


@pytest.mark.parametrize("obs_type", ["features", "image"])
def test_check_env_passes_without_warnings(obs_type):
    env = gymnasium.make("puzzles/Basic-v0", obs_type=obs_type)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_every_vt_level_and_variation_has_an_id():
    vt = get_family("vt")
    names = vt.puzzle_names("test") + vt.puzzle_names("train")
    assert len(names) == 227
    for name in names:
        spec = registry[env_id(name)]
        assert spec.kwargs == {"puzzle": name, "family": "vt"}
    assert env_id("Basic") == "puzzles/Basic-v0"
    assert env_id(names[-1]) == f"puzzles/{names[-1]}-v0"  # VT names need no change
    env = gymnasium.make(env_id(vt.puzzle_names("train")[0]))
    assert env.unwrapped.puzzle.name == vt.puzzle_names("train")[0]


def test_names_become_valid_ids():
    assert env_name("00000:001", "phyre-") == "phyre-00000-001"
    assert env_name("a b/c") == "a_b_c"


def test_random_episode_ends_within_the_attempt_cap():
    env = gymnasium.make("puzzles/Catapult-v0")
    env.reset(seed=0)
    env.action_space.seed(0)
    terminated = truncated = False
    steps = 0
    while not (terminated or truncated) and steps < 200:  # illegal actions use no attempt
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert obs in env.observation_space and 0.0 <= reward <= 1.0
        assert info["legal"] or reward == 0.0
        assert info["attempts"] <= 10
        steps += 1
    assert terminated == (info["status"] == "solved")
    assert truncated == (info["attempts"] == 10 and not terminated)
    assert terminated or truncated


def test_solved_terminates_with_reward_one():
    env = gymnasium.make("puzzles/Basic-v0")
    start, _ = env.reset()
    obs, reward, terminated, truncated, info = env.step(SOLVES_BASIC)
    assert (reward, terminated, truncated) == (1.0, True, False)
    assert info == {"legal": True, "status": "solved", "attempts": 1, "max_attempts": 10,
                    "action": puzzles.Action("obj1", 90.0, 400.0)}
    assert env.unwrapped.rollout.solved
    ball = env.unwrapped.rollout.track("Ball")[-1] / 600  # features: where the attempt left it
    assert np.allclose(obs[:2], ball) and not np.allclose(start[:2], ball)
    assert np.allclose(obs[2:], [1.0, 0.1])  # the reward, one attempt of 10 used


def test_the_attempt_cap_truncates():
    env = gymnasium.make("puzzles/Basic-v0")
    env.reset()
    for attempt in range(1, 11):
        obs, reward, terminated, truncated, info = env.step(MISSES_BASIC)
        assert not terminated and truncated == (attempt == 10) and reward < 1.0
    assert info["attempts"] == 10 and obs[-1] == 1.0


def test_illegal_action_scores_zero_and_counts_only_if_asked():
    env = gymnasium.make("puzzles/Basic-v0")
    start, _ = env.reset()
    obs, reward, terminated, truncated, info = env.step(ILLEGAL_IN_BASIC)
    assert (reward, terminated, truncated) == (0.0, False, False)
    assert info["legal"] is False and info["status"] == "illegal" and info["attempts"] == 0
    assert np.array_equal(obs, start)  # nothing was simulated
    counting = gymnasium.make("puzzles/Basic-v0", count_illegal=True)
    counting.reset()
    assert counting.step(ILLEGAL_IN_BASIC)[-1]["attempts"] == 1


def test_actions_outside_the_space_raise():
    env = gymnasium.make("puzzles/Basic-v0")
    env.reset()
    for bad in [(3, (0.5, 0.5)), (0, (1.5, 0.5)), (0, (0.5,)), "obj1"]:
        with pytest.raises(ValueError, match="not an action"):
            env.step(bad)


def test_image_observation_and_render_show_the_placed_tool():
    env = gymnasium.make("puzzles/Basic-v0", obs_type="image", render_mode="rgb_array")
    start, _ = env.reset()
    assert start.shape == (150, 150, 3) and start.dtype == np.uint8
    obs, *_ = env.step(SOLVES_BASIC)
    assert np.array_equal(obs, env.render())
    blue = (obs[..., 2] > 200) & (obs[..., 0] < 100)
    assert blue.any() and not ((start[..., 2] > 200) & (start[..., 0] < 100)).any()


@pytest.fixture
def ramp_ids():
    register_family(RAMP, replace=True)
    ids = register_family_envs("ramp")
    yield ids
    for id_ in ids:
        registry.pop(id_)
    FAMILIES.pop("ramp", None)


def test_another_family_registers_the_same_way(ramp_ids):
    assert ramp_ids == ["puzzles/ramp-Ramp-v0", "puzzles/ramp-Ramp_low-v0",
                        "puzzles/ramp-Ramp_high-v0"]
    assert env_id("Ramp", family="ramp") == env_id("ramp:Ramp") == ramp_ids[0]
    env = gymnasium.make("puzzles/ramp-Ramp-v0")
    assert env.action_space == gymnasium.spaces.Tuple(
        (gymnasium.spaces.Discrete(1), gymnasium.spaces.Box(0, 1, (1,), np.float32)))
    check_env(env.unwrapped)
    assert env.unwrapped.max_attempts == RAMP.max_attempts


def test_pyproject_declares_the_gymnasium_entry_point():
    tomllib = pytest.importorskip("tomllib")
    pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
    entry = tomllib.loads(pyproject.read_text())["project"]["entry-points"]["gymnasium.envs"]
    module, _, attr = entry["puzzles"].partition(":")
    assert getattr(sys.modules[module], attr) is puzzles.gym.register_envs
    assert isinstance(PuzzleEnv("Basic"), gymnasium.Env)
