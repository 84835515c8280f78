"""The PettingZoo parallel environment over the Rust core: `parallel_env(...)` returns one.

Each step hands the actions to the core in agent order and builds PettingZoo's per-agent
dictionaries from the arrays it gets back; rewards, observations and flow time are the core's.
Every agent is done at once: the episode terminates when every target is found (where the
scenario stops then) and is truncated at its length.
"""

from __future__ import annotations

import functools
import os
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from . import _adversar, _source

#: One colour per board character in `render_mode="rgb_array"` (RGB, 0-255).
_COLOURS = {
    "#": (40, 44, 52),
    " ": (235, 235, 230),
    "cooperative": (40, 110, 220),
    "adversary": (220, 60, 50),
    "missing": (240, 180, 30),
    "found": (80, 180, 90),
}
#: Pixels per grid cell in `rgb_array` frames.
_CELL = 8


def parallel_env(
    scenario: str | os.PathLike | None = None,
    map: str | os.PathLike | None = None,
    adversaries: int = 1,
    observation: str | None = None,
    seed: int | None = None,
    render_mode: str | None = None,
    **settings: Any,
) -> AdversarEnv:
    """A search-and-rescue environment, PettingZoo's `ParallelEnv`.

    `scenario` is a scenario file (path or TOML/JSON text); otherwise `map` is a map name
    (`training_room`, `map_a`, `map_b`), a path, map text, or `generate_map(seed)`'s output, and
    its last `adversaries` start digits are adversaries (default: `map_a` with one adversary).
    `observation` is `reference`, `local`, `memory` or `channels`; `seed` is the master seed of the
    environment's random stream. Other keywords are the scenario file's `[env]` settings
    (`reward="coverage"`, `targets={"mode": "random"}`, `episode_length=200`, ...), over the
    paper's defaults or the file's. `render_mode` is None, `"human"` (the board printed to the
    terminal after every reset and step), `"ansi"` or `"rgb_array"`.

    The environment pickles (and `copy.deepcopy`s) into an independent copy in the same state,
    mid-episode included, so SuperSuit's vectors, multiprocessing and process pools can copy it.
    """
    return AdversarEnv(scenario, map, adversaries, observation, seed, render_mode, **settings)


class AdversarEnv(ParallelEnv):
    """AdverSAR's gridworld with PettingZoo's parallel API; build it with `parallel_env`."""

    metadata = {"name": "adversar_v0", "render_modes": ["human", "ansi", "rgb_array"], "is_parallelizable": True}

    def __init__(self, scenario, map, adversaries, observation, seed, render_mode, **settings):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode {render_mode!r}: expected None, 'human', 'ansi' or 'rgb_array'")
        self.render_mode = render_mode
        self._env = _adversar.Env(*_source.resolve(scenario, map, adversaries, observation, seed, settings))
        roles = self._env.roles()
        self.roles = dict(zip((f"{role}_{i}" for i, role in enumerate(roles)), roles))
        self.possible_agents = list(self.roles)
        self.agents: list[str] = []
        self.observation = self._env.observation
        self.n_actions = self._env.n_actions
        # Wall bits, board, shares and distances lie in [0, 1], neighbour offsets in [-1, 1].
        self.state_space = spaces.Box(-1.0, 1.0, (self._env.state_dim,), np.float32)

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> spaces.Box:
        """Every agent's observation: `obs_dim` float32 values in [-1, 1]."""
        return spaces.Box(-1.0, 1.0, (self._env.obs_dim,), np.float32)

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> spaces.Discrete:
        """Up, down, left, right (and stay where the scenario has it)."""
        return spaces.Discrete(self._env.n_actions)

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Starts an episode; a seed reseeds the environment's stream, None continues it."""
        obs = self._env.reset(seed)
        self.agents = self.possible_agents[:]
        if self.render_mode == "human":
            self.render()
        return self._per_agent(obs), self._infos()

    def step(self, actions: dict[str, int]):
        """Every live agent's action; returns observations, rewards, terminations, truncations, infos."""
        missing = [a for a in self.agents if a not in actions]
        if not self.agents or missing:
            raise _adversar.AdversarError(
                "actions: the episode is over; call reset" if not self.agents else f"actions: none for {missing}"
            )
        obs, rewards, terminated, truncated = self._env.step([int(actions[a]) for a in self.possible_agents])
        agents = self.agents
        out = (
            self._per_agent(obs),
            {a: float(r) for a, r in zip(agents, rewards)},
            dict.fromkeys(agents, bool(terminated)),
            dict.fromkeys(agents, bool(truncated)),
            self._infos(),
        )
        if terminated or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return out

    def state(self) -> np.ndarray:
        """The centralised critic's global state (`state_space`)."""
        return self._env.state()

    def render(self):
        """The board as text (`ansi`), as an RGB array of `8 x 8` pixels per cell (`rgb_array`), or
        printed to standard output with the step count (`human`, returning None, as Gymnasium's
        human mode does; `reset` and `step` call it themselves)."""
        if self.render_mode is None:
            return None
        text = self._env.render_text()
        if self.render_mode == "human":
            print(f"t={self._env.info()[0]}\n{text}", flush=True)
            return None
        if self.render_mode == "ansi":
            return text
        rows = text.splitlines()
        frame = np.zeros((len(rows), len(rows[0]), 3), np.uint8)
        roles = list(self.roles.values())
        for r, line in enumerate(rows):
            for c, ch in enumerate(line):
                if ch.isdigit():
                    key = roles[int(ch) - 1]
                elif ch.isalpha():
                    key = "missing" if ch.isupper() else "found"
                else:
                    key = ch
                frame[r, c] = _COLOURS[key]
        return frame.repeat(_CELL, axis=0).repeat(_CELL, axis=1)

    def close(self):
        """Nothing to release: the environment lives in the Rust handle."""

    @property
    def trace_hash(self) -> str:
        """The trajectory hash of this episode (16 hex digits), the one the native and wasm tests compute."""
        return self._env.trace_hash()

    def positions(self) -> list[tuple[int, int]]:
        """Each agent's cell `(row, col)`, in `possible_agents` order."""
        return self._env.positions()

    def targets(self) -> list[tuple[int, int]]:
        """This episode's target cells `(row, col)`."""
        return self._env.targets()

    def _per_agent(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        return {a: obs[i] for i, a in enumerate(self.possible_agents) if a in self.agents}

    def _infos(self) -> dict[str, dict[str, Any]]:
        t, coop, adv, found, spoofed, flow_time = self._env.info()
        info = {
            "t": t,
            "flow_time": flow_time,
            "coop_reward": coop,
            "adv_reward": adv,
            "newly_found": found,
            "newly_spoofed": spoofed,
        }
        return {a: dict(info, role=self.roles[a]) for a in self.agents}
