"""The core's classical policies (nearest unvisited, frontier, lure, shadow, trap, random, none) and
trained policy folders as opponents or baselines for agents of a `parallel_env`."""

from __future__ import annotations

from pathlib import Path

from . import _adversar
from .parallel import AdversarEnv


class BaselinePolicy:
    """A classical policy by name driving `agents` of `env`, drawing from stream `stream` of `seed`.

    Call `reset(env)` after every `env.reset` and `act(env)` before every step. It pickles (and
    `copy.deepcopy`s) with its stream's position and what it remembers of the episode, so a copy
    pickled beside a copy of `env` takes the same actions as the original.
    """

    def __init__(self, name: str, env: AdversarEnv, agents: list[str], seed: int, stream: int):
        self.agents = list(agents)
        index = {a: i for i, a in enumerate(env.possible_agents)}
        self._policy = _adversar.Baseline(name, [index[a] for a in self.agents], seed, stream)

    def reset(self, env: AdversarEnv) -> None:
        """Forgets the previous episode."""
        self._policy.reset(env._env)

    def act(self, env: AdversarEnv) -> dict[str, int]:
        """This policy's action for each of its agents."""
        return dict(zip(self.agents, self._policy.act(env._env)))


class LearnedPolicy:
    """A trained policy folder (`manifest.json` and `policy.safetensors`, as `adversar train`,
    `adversar shared train` and `pretrained/` hold them) driving `agents` of `env` on `side`
    (`"cooperative"` or `"adversary"`), sampling from stream `stream` of `seed`.

    A shared policy (`adversar shared train`, `pretrained/shared`) plays any number of agents of
    its side; `env` must then use `observation="channels"`. A goal searcher (`adversar goal
    train`, `pretrained/goal`) plays any number of searchers with any observation. The policy is checked against `env`
    when it is made and refused with the reason when it cannot play it.
    """

    def __init__(self, folder, env: AdversarEnv, agents: list[str], side: str = "cooperative", seed: int = 0, stream: int = 0):
        folder = Path(folder)
        self.agents = list(agents)
        index = {a: i for i, a in enumerate(env.possible_agents)}
        manifest = (folder / "manifest.json").read_text()
        weights = (folder / "policy.safetensors").read_bytes()
        self._policy = _adversar.Learned(manifest, weights, side, [index[a] for a in self.agents], env._env, seed, stream)

    def reset(self, env: AdversarEnv) -> None:
        """Forgets the previous episode."""
        self._policy.reset(env._env)

    def act(self, env: AdversarEnv) -> dict[str, int]:
        """This policy's action for each of its agents."""
        return dict(zip(self.agents, self._policy.act(env._env)))
