"""PettingZoo's own checks (`parallel_api_test`, `parallel_seed_test`, `render_test`) on every map and
observation."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import MAPS, OBSERVATIONS
from pettingzoo.test import parallel_api_test, parallel_seed_test, render_test
from pettingzoo.utils.conversions import parallel_to_aec

import adversar


@pytest.mark.parametrize("observation", OBSERVATIONS)
@pytest.mark.parametrize("map_name", list(MAPS))
def test_parallel_api(map_name, observation):
    env = adversar.parallel_env(map=MAPS[map_name], observation=observation, seed=1)
    parallel_api_test(env, num_cycles=600)


@pytest.mark.parametrize("observation", OBSERVATIONS)
@pytest.mark.parametrize("map_name", list(MAPS))
def test_parallel_seed(map_name, observation):
    # Random targets make the seed matter for the observations, not only for the transitions.
    parallel_seed_test(
        lambda: adversar.parallel_env(
            map=MAPS[map_name], observation=observation, seed=5, targets={"mode": "random"}
        ),
        num_cycles=300,
    )


@pytest.mark.parametrize("observation", OBSERVATIONS)
def test_observations_and_state_lie_in_their_spaces(observation):
    env = adversar.parallel_env(map=MAPS["generated"], observation=observation, seed=2, episode_length=200)
    obs, _ = env.reset(seed=2)
    rng = np.random.default_rng(0)
    steps = 0
    while env.agents:
        for agent, o in obs.items():
            assert env.observation_space(agent).contains(o), (agent, o.min(), o.max())
        assert env.state_space.contains(env.state())
        obs, *_ = env.step({a: int(rng.integers(env.n_actions)) for a in env.agents})
        steps += 1
    assert steps == 200


def test_a_seed_replays_the_episode_and_another_seed_does_not():
    def episode(seed):
        env = adversar.parallel_env(map="map_a", seed=0, targets={"mode": "random"})
        env.reset(seed=seed)
        actions = np.random.default_rng(1).integers(4, size=(100, 3))
        for row in actions:
            env.step(dict(zip(env.possible_agents, row)))
        return env.trace_hash, env.targets()

    assert episode(11) == episode(11)
    assert episode(11) != episode(12)


@pytest.mark.parametrize("map_name", ["map_b", "generated"])
def test_render(map_name, capsys):
    # PettingZoo's render test plays an AEC environment in every mode of the metadata, "human" first.
    render_test(lambda render_mode=None: parallel_to_aec(adversar.parallel_env(map=MAPS.get(map_name, map_name), seed=3, render_mode=render_mode)))
    board = adversar.parallel_env(map=MAPS.get(map_name, map_name), seed=3, render_mode="ansi")
    board.reset()
    printed = capsys.readouterr().out
    assert f"t=0\n{board.render()}" in printed, "human mode printed the board after the reset"
