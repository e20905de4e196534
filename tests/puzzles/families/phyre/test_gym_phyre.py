"""PHYRE's tasks as Gymnasium environments: registered on import, one id form, check_env."""

import re
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.envs.registration import parse_env_id, registry
from gymnasium.utils.env_checker import check_env
from hypothesis import given
from hypothesis import strategies as st

import puzzles.gym  # noqa: F401  (registers the ids)
from puzzles.families import get_family
from puzzles.gym import env_id, env_name, env_prefix

TASK = "00007:008"
TASK_ID = "puzzles/phyre-00007-008-v0"
DOCS = Path(__file__).resolve().parents[4] / "docs"


def test_every_phyre_task_is_registered_under_its_id():
    names = get_family("phyre").puzzle_names("all")
    assert len(names) == 2500
    for name in names:
        assert registry[env_id(name, family="phyre")].kwargs == {"puzzle": name,
                                                                  "family": "phyre"}


def test_env_id_works_for_every_family_and_both_name_forms():
    assert env_id(TASK, family="phyre") == env_id(f"phyre:{TASK}") == TASK_ID
    assert env_id("Basic") == env_id("vt:Basic") == env_id("Basic", family="vt")
    assert env_id("Basic") == "puzzles/Basic-v0"
    assert env_prefix("phyre") == "phyre-" and env_prefix("vt") == ""
    with pytest.raises(ValueError, match="unknown family 'nope'"):
        env_id("x", family="nope")


@pytest.mark.parametrize("obs_type", ["features", "image"])
def test_check_env_passes_on_a_phyre_task(obs_type):
    env = gymnasium.make(TASK_ID, obs_type=obs_type)
    assert env.unwrapped.puzzle.name == f"phyre:{TASK}"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    if obs_type == "image":
        assert env.observation_space.shape == (64, 64, 3)


def test_a_phyre_step_is_one_attempt_of_a_hundred():
    env = gymnasium.make(TASK_ID)
    env.reset(seed=0)
    assert env.action_space == gymnasium.spaces.Tuple(
        (gymnasium.spaces.Discrete(1), gymnasium.spaces.Box(0, 1, (3,), np.float32)))
    obs, reward, terminated, truncated, info = env.step((0, (0.5, 0.9, 0.3)))
    assert info["legal"] and info["attempts"] == 1 and info["max_attempts"] == 100
    assert 0.0 <= reward <= 1.0 and not truncated and obs in env.observation_space


@given(st.text(max_size=30))
def test_any_name_becomes_an_id_gymnasium_parses_back(name):
    name_part = env_name(name, "fam-")
    assert re.fullmatch(r"[A-Za-z0-9_.-]+", name_part)
    assert parse_env_id(f"puzzles/{name_part}-v0") == ("puzzles", name_part, 0)


def test_the_docs_give_the_one_prefix_of_the_code():
    api = (DOCS / "api.md").read_text(encoding="utf-8")
    assert TASK_ID in api
    assert not re.search(r"puzzles/phyre[._:]", api)
