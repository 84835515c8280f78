"""The fast path: `VecEnv` steps N environments in one call, NumPy arrays in and out.

No per-agent dictionaries and no Python loop over environments or agents: `step` passes an
`(num_envs, agents)` integer array to the Rust core, which writes observations, rewards, flags
and flow times into arrays allocated once here. An environment whose episode ends is reset in
the same call (its `obs` row is the new episode's first observation; `final_obs` holds the last).
"""

from __future__ import annotations

import os
from typing import Any, NamedTuple

import numpy as np

from . import _adversar, _source


class VecStep(NamedTuple):
    """What `VecEnv.step` returns; the arrays are overwritten by the next step (copy to keep them)."""

    obs: np.ndarray  #: `(num_envs, agents, obs_dim)` float32, after any reset
    rewards: np.ndarray  #: `(num_envs, agents)` float32, each agent's team reward
    terminated: np.ndarray  #: `(num_envs,)` bool: every target found (where the scenario stops then)
    truncated: np.ndarray  #: `(num_envs,)` bool: the episode hit its length
    flow_time: np.ndarray  #: `(num_envs,)` int64: the step every target was found, else -1
    lengths: np.ndarray  #: `(num_envs,)` int64: steps of the episode so far (its length where it ended)
    final_obs: np.ndarray  #: `(num_envs, agents, obs_dim)` float32: last observations where an episode ended


class VecEnv:
    """`num_envs` environments of one scenario; environment `e` draws from `stream_seed(seed, e)`.

    The arguments are those of `parallel_env` (scenario or map, adversaries, observation, seed,
    `[env]` settings). Agents are in the order of `roles`, cooperative ones first. It pickles into
    an independent copy of every environment in its current state.
    """

    def __init__(
        self,
        num_envs: int,
        scenario: str | os.PathLike | None = None,
        map: str | os.PathLike | None = None,
        adversaries: int = 1,
        observation: str | None = None,
        seed: int | None = None,
        **settings: Any,
    ):
        self._env = _adversar.VecEnv(num_envs, *_source.resolve(scenario, map, adversaries, observation, seed, settings))
        self.num_envs = num_envs
        self.roles: list[str] = self._env.roles()
        self.n_agents, self.obs_dim, self.n_actions = self._env.n_agents, self._env.obs_dim, self._env.n_actions
        self.state_dim = self._env.state_dim
        shape = (num_envs, self.n_agents, self.obs_dim)
        self._out = VecStep(
            np.zeros(shape, np.float32),
            np.zeros((num_envs, self.n_agents), np.float32),
            np.zeros(num_envs, bool),
            np.zeros(num_envs, bool),
            np.zeros(num_envs, np.int64),
            np.zeros(num_envs, np.int64),
            np.zeros(shape, np.float32),
        )

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Starts every episode (reseeding environment `e` to `stream_seed(seed, e)` when given)."""
        return self._env.reset(seed)

    def step(self, actions: np.ndarray) -> VecStep:
        """Steps every environment with `actions`, an `(num_envs, agents)` integer array."""
        self._env.step(np.ascontiguousarray(actions, dtype=np.int64), *self._out)
        return self._out

    def state(self) -> np.ndarray:
        """Every environment's critic state, `(num_envs, state_dim)`."""
        return self._env.state()

    def __len__(self) -> int:
        return self.num_envs
