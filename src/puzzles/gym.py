r"""The puzzles as Gymnasium environments: one step is one attempt.

    import gymnasium
    import puzzles.gym  # registers the ids (or make("puzzles.gym:puzzles/Basic-v0"))

    env = gymnasium.make("puzzles/Basic-v0")              # obs_type="features" by default
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step((0, (0.15, 0.67)))   # obj1 at (90, 402)

**Ids.** Every puzzle of a family in :data:`ENV_FAMILIES` is registered as
``puzzles/<prefix><name>-v0``, the prefix being ``"<family>-"`` (:func:`env_prefix`), except
that Virtual Tools has none: its 20 levels are ``puzzles/Basic-v0`` ... ``puzzles/Unsupport-v0``
and its 207 variations keep their names too (``puzzles/Basic_Basic_20240419-224009-v0``).
PHYRE's 2,500 tasks are ``puzzles/phyre-00000-000-v0`` ... ``puzzles/phyre-00024-099-v0``:
the qualified name :func:`~puzzles.families.load_puzzle` takes (``"phyre:00007:008"``) with
every ``":"`` made ``"-"``, since :func:`gymnasium.make` reads a ``":"`` as ``module:id`` and
fails on a second one. :func:`env_name` makes a name a valid id (``":"`` to ``"-"``, any other
character than ``A-Z a-z 0-9 _ . -`` to ``"_"``; no Virtual Tools name needs it),
:func:`env_id` gives the id of a puzzle of any family (``env_id("phyre:00007:008")``), and a
registered id's ``gymnasium.spec(id).kwargs`` names its family and puzzle.

**Registration.** Importing this module registers all ids (again is harmless; PHYRE's add
about half a second, reading its task list). Gymnasium < 1.0 also imports it by itself on
``import gymnasium`` through the ``gymnasium.envs`` entry point of the installed package;
Gymnasium 1.x dropped entry-point plugins, so there ``import puzzles.gym`` (or the
``"puzzles.gym:"`` prefix of an id) is needed. Another family registers with one call,
:func:`register_family_envs` (its ids ``puzzles/<family>-<name>-v0``), or by an entry in
:data:`ENV_FAMILIES` before the import. A PHYRE task's env takes the action ``(0, (x, y, r))``
(the ball, in PHYRE's unit cube), allows 100 attempts, and at the default ``image_scale`` its
pictures are 64 x 64; ``PuzzleEnv("00007:008", family="phyre")`` builds one directly.

**Actions** follow the puzzle's :class:`~puzzles.actions.ActionSpace`: a
``Tuple(Discrete(k), Box(0, 1, (c,)))`` of the category index (Virtual Tools: the tool's
index in ``puzzle.tool_names``) and the ``c`` continuous values scaled to the unit cube
between ``space.lower`` and ``space.upper`` (Virtual Tools: ``(x / width, y / height)``, y up,
as in the space's unit encoding). :meth:`PuzzleEnv.to_action` gives the puzzle's own action.

**Observations** (``obs_type``), both of the scene as the last attempt left it (the scene at
rest before anything is placed, after :meth:`~PuzzleEnv.reset` and after an illegal action):

* ``"features"``: ``float32`` of length ``2 n + 2``: the ``n`` dynamic objects'
  (``puzzle.dynamic_objects()``) positions as ``(x / width, y / height)``, clipped to
  ``[0, 1]``, then the last attempt's reward and the fraction of the attempts used;
* ``"image"``: the RGB picture (``uint8``, ``H x W x 3``) of :func:`puzzles.render.draw_scene`
  at ``image_scale`` pixels per world unit (Virtual Tools at the default 0.25: 150 x 150), with
  the placed tool. ``render()`` (``render_mode="rgb_array"``) returns the same picture.

**Rewards and ends.** The reward is the attempt's score by the family's objective
(:func:`puzzles.score.score`: the paper's score on Virtual Tools, the hold objective on PHYRE;
1 when solved, else in ``[0, 0.9]``); ``terminated`` means solved; ``truncated`` means the
family's attempt cap (``family.max_attempts``, 10 for Virtual Tools) was reached unsolved.

**Illegal actions** (a placement overlapping an object or leaving the world) are not
simulated: reward 0, ``info["legal"] = False``, and no attempt is counted, so an episode has
at most ``max_attempts`` real attempts (with ``count_illegal=True`` they use up an attempt, as
in a game that wastes the turn). Wrap the env in ``TimeLimit`` for an agent that could propose
illegal actions forever. An action outside the action space raises ``ValueError``.

``info`` holds plain values: ``legal``, ``status`` (``"solved"``, ``"unsolved"``,
``"illegal"``; ``None`` after reset), ``attempts`` (counted so far), ``max_attempts`` and
``action`` (the puzzle's action). The last attempt's :class:`~puzzles.rollout.Rollout`
(trajectory included) is ``env.unwrapped.rollout``.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

# Gymnasium < 1.0 imports this module from its own package import (the entry point), when
# only the registration module and core are bound: import from those, not from the top.
from gymnasium.core import Env
from gymnasium.envs.registration import EnvSpec, registry
from gymnasium.spaces import Box, Discrete, Tuple

from puzzles.families import Family, get_family, split_name
from puzzles.puzzle import Puzzle
from puzzles.render import draw_scene
from puzzles.score import score

__all__ = ["ENV_FAMILIES", "NAMESPACE", "PuzzleEnv", "env_id", "env_name", "env_prefix",
           "register_envs", "register_family_envs"]

NAMESPACE = "puzzles"
"""The namespace of every id (and the name of the entry point)."""

ENV_FAMILIES: dict[str, str] = {"vt": "", "phyre": "phyre-"}
"""Families whose puzzles :func:`register_envs` registers, with the prefix of their names."""

VERSION = 0

_INVALID = re.compile(r"[^A-Za-z0-9_.-]")
_REGISTERED_PREFIXES: dict[str, str] = {}  # family name -> the prefix it was registered with


def env_name(puzzle_name: str, prefix: str = "") -> str:
    r"""The id's name part for a puzzle: ``prefix + puzzle_name`` with every ``":"`` made
    ``"-"`` and every other character than ``A-Z a-z 0-9 _ . -`` made ``"_"``
    (``env_name("00007:008", "phyre-") == "phyre-00007-008"``)."""
    return _INVALID.sub("_", (prefix + puzzle_name).replace(":", "-"))


def env_prefix(family: str | Family) -> str:
    r"""The prefix of a family's ids: the one it was registered with, else its entry in
    :data:`ENV_FAMILIES`, else ``"<family name>-"``.

    Raises:
        ValueError: no such family (:func:`~puzzles.families.get_family`).
    """
    name = get_family(family).name
    default = ENV_FAMILIES.get(name, f"{name}-")
    return _REGISTERED_PREFIXES.get(name, default)


def env_id(puzzle_name: str, family: str | Family | None = None) -> str:
    r"""The id of a puzzle of any family: ``env_id("Basic") == "puzzles/Basic-v0"``,
    ``env_id("phyre:00007:008") == env_id("00007:008", family="phyre")
    == "puzzles/phyre-00007-008-v0"``.

    Args:
        puzzle_name: a name within ``family``, or (``family=None``) a qualified name
            ``"FAMILY:NAME"`` or a bare Virtual Tools name, as
            :func:`~puzzles.families.load_puzzle` takes.
        family: the family (its name, ``"module:attribute"`` or object).

    Raises:
        ValueError: no such family.
    """
    if family is None:
        family, puzzle_name = split_name(puzzle_name)
    return f"{NAMESPACE}/{env_name(puzzle_name, env_prefix(family))}-v{VERSION}"


def register_family_envs(family: str | Family, prefix: str | None = None) -> list[str]:
    r"""Register every puzzle of every split of ``family`` as ``puzzles/<prefix><name>-v0``;
    ids already registered are kept. Returns the ids, in the family's order.

    ``family`` is what :func:`~puzzles.families.get_family` takes: a registered name, a
    ``"module:attribute"`` (found again in any process) or a :class:`~puzzles.families.Family`
    (which :func:`gymnasium.make` then finds by its name, so it must be registered).
    ``prefix`` defaults to :func:`env_prefix` (``"<family>-"``); the one used is what
    :func:`env_id` gives for the family afterwards.

    Raises:
        ValueError: two puzzles of the family get the same id.
    """
    lookup = family if isinstance(family, str) else family.name
    family = get_family(family)
    prefix = env_prefix(family) if prefix is None else prefix
    ids: dict[str, str] = {}
    for split in family.splits:
        for name in family.puzzle_names(split):
            id_ = f"{NAMESPACE}/{env_name(name, prefix)}-v{VERSION}"
            if ids.setdefault(id_, name) != name:
                raise ValueError(f"puzzles {ids[id_]!r} and {name!r} would both be {id_!r}")
    for id_, name in ids.items():
        if id_ not in registry:
            # What gymnasium's register() does, without its scan of the whole registry for
            # another version of each id (quadratic: 0.8 s for PHYRE's 2,500); every id here is
            # -v0 and none is registered unversioned.
            registry[id_] = EnvSpec(id=id_, entry_point=f"{__name__}:PuzzleEnv",
                                    kwargs={"puzzle": name, "family": lookup})
    _REGISTERED_PREFIXES[family.name] = prefix
    return list(ids)


def register_envs() -> list[str]:
    r"""Register the puzzles of every family in :data:`ENV_FAMILIES` (the entry point)."""
    return [i for name, prefix in ENV_FAMILIES.items() for i in register_family_envs(name, prefix)]


class PuzzleEnv(Env):
    r"""One puzzle as an environment; one step is one attempt (see the module docstring).

    Args:
        puzzle: a puzzle name of ``family``, or a :class:`~puzzles.puzzle.Puzzle`.
        family: the family (its name or object): the attempt cap and the name lookup.
        obs_type: ``"features"`` or ``"image"``.
        image_scale: pixels per world unit of image observations and of ``render()``.
        count_illegal: whether an illegal action uses up an attempt.
        render_mode: ``None`` or ``"rgb_array"``.

    Attributes:
        puzzle: the :class:`~puzzles.puzzle.Puzzle`.
        max_attempts: the family's attempt cap.
        rollout: the last attempt's rollout (``None`` after reset).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(self, puzzle: str | Puzzle = "Basic", family: str | Family = "vt",
                 obs_type: str = "features", image_scale: float = 0.25,
                 count_illegal: bool = False, render_mode: str | None = None) -> None:
        if obs_type not in ("features", "image"):
            raise ValueError(f"obs_type must be 'features' or 'image', got {obs_type!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.family = get_family(family)
        self.puzzle = puzzle if isinstance(puzzle, Puzzle) else self.family.load_puzzle(puzzle)
        self.max_attempts = self.family.max_attempts
        self.obs_type, self.image_scale = obs_type, float(image_scale)
        self.count_illegal, self.render_mode = count_illegal, render_mode
        space = self.puzzle.action_space
        self._lower, self._span = space.lower, space.upper - space.lower
        self.action_space = Tuple((Discrete(len(space.categories)),
                                   Box(0.0, 1.0, (len(space.lower),), dtype=np.float32)))
        self._objects = self.puzzle.dynamic_objects()
        if obs_type == "features":
            self.observation_space = Box(0.0, 1.0, (2 * len(self._objects) + 2,),
                                         dtype=np.float32)
        else:
            shape = self._picture(None).shape
            self.observation_space = Box(0, 255, shape, dtype=np.uint8)
        self._attempts, self._last = 0, None
        self.rollout = None

    # ---- actions ----------------------------------------------------------------------------
    def to_action(self, action: Any) -> Any:
        r"""The puzzle's action for an action of :attr:`action_space` (Virtual Tools: an
        :class:`~puzzles.actions.Action` ``(tool, x, y)`` in world units).

        Raises:
            ValueError: ``action`` is not in the action space.
        """
        try:
            category, unit = action
            unit = np.asarray(unit, dtype=float)  # scaled in double: 0.15 of 600 px is 90.0
            ok = (category, unit.astype(np.float32)) in self.action_space
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"not an action of {self.action_space}: {action!r}")
        return self.puzzle.action_space.join(int(category), self._lower + unit * self._span)

    # ---- the episode ------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._attempts, self._last, self.rollout = 0, None, None
        return self._observe(None, 0.0), self._info(None, None)

    def step(self, action: Any):
        puzzle_action = self.to_action(action)
        rollout = self.rollout = self.puzzle.run(puzzle_action)
        reward = float(score(self.puzzle, rollout))
        if rollout.legal or self.count_illegal:
            self._attempts += 1
        self._last = rollout if rollout.legal else None
        terminated = rollout.solved
        truncated = not terminated and self._attempts >= self.max_attempts
        return (self._observe(self._last, reward), reward, terminated, truncated,
                self._info(puzzle_action, rollout))

    def render(self) -> np.ndarray | None:
        r"""The picture of the current scene (``render_mode="rgb_array"``), else ``None``."""
        return None if self.render_mode is None else self._picture(self._last)

    # ---- observations -----------------------------------------------------------------------
    def _observe(self, rollout, reward: float) -> np.ndarray:
        if self.obs_type == "image":
            return self._picture(rollout)
        source = self.puzzle.baseline if rollout is None else rollout
        rows = [source.names.index(n) for n in self._objects]
        size = np.array([self.puzzle.width, self.puzzle.height])
        positions = np.clip(source.positions[-1 if rollout is not None else 0, rows] / size, 0, 1)
        extra = [reward, self._attempts / self.max_attempts]
        return np.concatenate([positions.ravel(), extra]).astype(np.float32)

    def _picture(self, rollout) -> np.ndarray:
        r"""The scene at the end of a legal rollout (with its tool), or at rest for ``None``."""
        if rollout is None:
            image = draw_scene(self.puzzle, scale=self.image_scale, antialias=1)
        else:
            placed = self.puzzle.action_space.placement(rollout.action)  # a disc: a circle
            poses = {n: (*rollout.positions[-1, j], rollout.angles[-1, j])
                     for j, n in enumerate(rollout.names)}
            image = draw_scene(self.puzzle, poses, tool=placed, scale=self.image_scale,
                               antialias=1)
        return np.asarray(image, dtype=np.uint8)

    def _info(self, action: Any, rollout) -> dict[str, Any]:
        return {"legal": rollout is None or rollout.legal,
                "status": None if rollout is None else str(rollout.status),
                "attempts": self._attempts, "max_attempts": self.max_attempts,
                "action": action}


register_envs()
