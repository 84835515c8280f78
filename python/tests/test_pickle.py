"""Pickling: `parallel_env`'s environment, `VecEnv` and `BaselinePolicy` copy into equal, independent
objects (same settings, same state mid-episode, the same next observations for the same actions),
through `pickle`, `cloudpickle`, `copy.deepcopy` and a process pool."""

from __future__ import annotations

import copy
import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import cloudpickle
import numpy as np
import pytest
from conftest import MAPS, OBSERVATIONS

import adversar

#: Settings whose episode state differs in kind: the paper's, random targets, and per-agent copies
#: of the team's knowledge (a communication radius and a falsifying adversary).
SETTINGS = {
    "paper": {},
    "random_targets": {"targets": {"mode": "random"}},
    "copies": {"comm_radius": 3, "falsify": True},
}

#: Ways a user's tools copy an object.
COPIERS = {
    "pickle": lambda x: pickle.loads(pickle.dumps(x, protocol=pickle.HIGHEST_PROTOCOL)),
    "pickle_protocol_0": lambda x: pickle.loads(pickle.dumps(x, protocol=0)),
    "cloudpickle": lambda x: cloudpickle.loads(cloudpickle.dumps(x)),
    "deepcopy": copy.deepcopy,
}


def random_actions(env, steps: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(env.n_actions, size=(steps, len(env.possible_agents)))


def play(env, actions) -> list:
    """Steps `env` with each row of `actions`, resetting where an episode ends; everything it gave."""
    seen = []
    for row in actions:
        if not env.agents:
            seen.append(("reset", *env.reset()))
        seen.append(("step", *env.step(dict(zip(env.possible_agents, row.tolist())))))
        seen.append(("after", env.trace_hash, env.state(), env.positions(), env.targets()))
    return seen


def play_baselines(env, policies, steps: int) -> tuple[list, object]:
    """Plays `steps` steps of `policies` (resetting them with `env`); every action and what `env`
    gave, and the environment and policies as they end. Module-level, so a process pool can run it."""
    seen = []
    for _ in range(steps):
        if not env.agents:
            seen.append(("reset", *env.reset()))
            for policy in policies:
                policy.reset(env)
        actions = {k: v for policy in policies for k, v in policy.act(env).items()}
        seen.append(("step", actions, *env.step(actions), env.trace_hash))
    return seen, (env, policies)


def assert_same(a, b, where="") -> None:
    """Equal nested dictionaries, sequences, arrays and values."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), where
        for k in a:
            assert_same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=where)
    else:
        assert a == b, (where, a, b)


@pytest.mark.parametrize("setting", list(SETTINGS))
@pytest.mark.parametrize("observation", OBSERVATIONS)
@pytest.mark.parametrize("map_name", ["map_b", "generated"])
def test_an_environment_pickled_mid_episode_plays_on_as_the_original(map_name, observation, setting):
    env = adversar.parallel_env(map=MAPS.get(map_name, map_name), observation=observation, seed=4, episode_length=60, **SETTINGS[setting])
    env.reset(seed=4)
    play(env, random_actions(env, 37, seed=1))
    twin = pickle.loads(pickle.dumps(env))
    assert twin is not env and twin._env is not env._env
    assert twin._env == env._env
    assert (twin.agents, twin.trace_hash, twin.render_mode) == (env.agents, env.trace_hash, env.render_mode)
    # 150 more steps cross two resets of 60-step episodes, so the streams matter beyond this one.
    later = random_actions(env, 150, seed=2)
    assert_same(play(twin, later), play(env, later))
    assert twin._env == env._env


@pytest.mark.parametrize("copier", list(COPIERS))
def test_every_way_of_copying_gives_an_equal_independent_environment(copier):
    env = adversar.parallel_env(map=MAPS["generated"], observation="memory", seed=6, targets={"mode": "random"})
    env.reset(seed=6)
    play(env, random_actions(env, 20, seed=3))
    saved = pickle.dumps(env)
    twin = COPIERS[copier](env)
    assert twin._env == env._env
    play(twin, random_actions(env, 15, seed=4))
    assert twin._env != env._env, "the copy moved on"
    assert pickle.loads(saved)._env == env._env, "and the original did not"
    assert twin.trace_hash != env.trace_hash


def test_an_environment_never_reset_pickles_too():
    env = adversar.parallel_env(map="map_a", seed=9, render_mode="ansi")
    twin = pickle.loads(pickle.dumps(env))
    assert twin._env == env._env and twin.agents == []
    assert_same(twin.reset(seed=1), env.reset(seed=1))
    assert twin.render() == env.render()


def test_environments_of_other_settings_are_not_equal():
    a = adversar.parallel_env(map="map_a", seed=1)
    assert a._env == adversar.parallel_env(map="map_a", seed=1)._env
    assert a._env != adversar.parallel_env(map="map_a", seed=2)._env
    assert a._env != adversar.parallel_env(map="map_a", seed=1, episode_length=99)._env
    assert a._env != adversar.parallel_env(map="map_b", seed=1)._env


def test_a_state_from_another_scenario_is_refused():
    env = adversar.parallel_env(map="map_a", seed=1)
    # A smaller map: the core's restore checks the snapshot's sizes against the scenario's.
    _, _, state = adversar.parallel_env(map=adversar.generate_map(1, rows=12, cols=12), seed=1)._env.__reduce__()
    with pytest.raises(adversar.AdversarError, match="snapshot"):
        env._env.__setstate__(state)
    with pytest.raises(adversar.AdversarError, match="state"):
        env._env.__setstate__(b"not json")


@pytest.mark.parametrize("field, edit", [
    # Lists of one length, but not the environment's agent count.
    ("`goals` has 1 entries, the environment has 3 agents",
     lambda m: m.update(goals=m["goals"][:1], last=m["last"][:1], still=m["still"][:1])),
    ("`last[0]` is row 99, column 1, outside", lambda m: m["last"].__setitem__(0, [99, 1])),
    ("`goals[1]` is row 0, column 99, outside", lambda m: m["goals"].__setitem__(1, [0, 99])),
])
def test_a_baseline_state_that_does_not_fit_the_environment_is_a_value_error_naming_the_field(field, edit):
    import json

    env = adversar.parallel_env(map="map_a", adversaries=1, seed=1)
    env.reset(seed=1)
    policy = adversar.BaselinePolicy("nearest", env, env.possible_agents[:2], seed=0, stream=1)
    policy.reset(env)
    env.step({**policy.act(env), env.possible_agents[2]: 0})
    _, _, state = policy._policy.__reduce__()
    tagged = json.loads(state)
    edit(tagged["state"]["memory"])
    policy._policy.__setstate__(json.dumps(tagged).encode())
    with pytest.raises(ValueError, match="policy memory") as refused:
        policy.act(env)
    assert field in str(refused.value)
    assert isinstance(refused.value, adversar.AdversarError)


@pytest.mark.parametrize("observation", OBSERVATIONS)
def test_a_vector_environment_pickled_mid_run_steps_on_as_the_original(observation):
    vec = adversar.VecEnv(4, map=MAPS["generated"], observation=observation, seed=3, episode_length=50, targets={"mode": "random"})
    vec.reset(seed=8)
    rng = np.random.default_rng(0)
    for a in rng.integers(vec.n_actions, size=(70, 4, vec.n_agents)):
        vec.step(a)
    twin = pickle.loads(pickle.dumps(vec))
    assert twin._env == vec._env and twin._env is not vec._env
    for a in rng.integers(vec.n_actions, size=(120, 4, vec.n_agents)):
        out, twin_out = vec.step(a), twin.step(a)
        for x, y in zip(out, twin_out):
            np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(twin.state(), vec.state())
    # A reset without a seed continues every environment's stream, so the streams came across too.
    np.testing.assert_array_equal(twin.reset(), vec.reset())
    assert twin._env == vec._env
    twin.step(np.zeros((4, vec.n_agents), np.int64))
    assert twin._env != vec._env


@pytest.mark.parametrize("name", ["nearest", "nearest-trusting", "frontier", "lure", "random", "shadow", "trap"])
def test_a_baseline_policy_pickled_with_its_environment_acts_as_the_original(name):
    # Random transitions get agents stuck now and then, so the policies' memory of that matters too.
    env = adversar.parallel_env(map="map_b", adversaries=1, seed=5, random_transition=0.3, comm_radius=4, episode_length=150)
    env.reset(seed=5)
    agents = env.possible_agents
    policies = [adversar.BaselinePolicy(name, env, agents[:-1], 5, 1), adversar.BaselinePolicy("random", env, agents[-1:], 5, 2)]
    for p in policies:
        p.reset(env)
    for _ in range(4):
        play_baselines(env, policies, 45)
        twin_env, twin_policies = pickle.loads(pickle.dumps((env, policies)))
        assert [t._policy == p._policy for t, p in zip(twin_policies, policies)] == [True, True]
        assert twin_policies[0].agents == policies[0].agents
        assert_same(play_baselines(twin_env, twin_policies, 200)[0], play_baselines(env, policies, 200)[0])


def test_policies_of_other_settings_or_moves_are_not_equal():
    env = adversar.parallel_env(map="map_a", seed=1)
    env.reset()
    a = adversar.BaselinePolicy("random", env, ["cooperative_0"], 1, 1)
    assert a._policy == adversar.BaselinePolicy("random", env, ["cooperative_0"], 1, 1)._policy
    assert a._policy != adversar.BaselinePolicy("random", env, ["cooperative_0"], 1, 2)._policy
    assert a._policy != adversar.BaselinePolicy("nearest", env, ["cooperative_0"], 1, 1)._policy
    twin = copy.deepcopy(a)
    twin.act(env)
    assert twin._policy != a._policy, "acting drew from the copy's stream alone"


def test_the_handles_pickle_on_another_thread():
    # A multiprocessing queue pickles what it sends on its feeder thread, not the caller's.
    env = adversar.parallel_env(map="map_a", seed=1)
    env.reset()
    policy = adversar.BaselinePolicy("nearest", env, env.possible_agents[:2], 1, 1)
    vec = adversar.VecEnv(2, map="map_a")
    with ThreadPoolExecutor(1) as thread:
        twin_env, twin_policy, twin_vec = pickle.loads(thread.submit(pickle.dumps, (env, policy, vec)).result())
    assert (twin_env._env, twin_policy._policy, twin_vec._env) == (env._env, policy._policy, vec._env)


def test_environments_sent_to_a_process_pool_play_as_they_do_here():
    jobs = []
    for seed in range(3):
        env = adversar.parallel_env(map=MAPS["generated"], observation="memory", seed=seed, episode_length=80, random_transition=0.2)
        env.reset(seed=seed)
        agents = env.possible_agents
        policies = [adversar.BaselinePolicy("frontier", env, agents[:-1], seed, 1), adversar.BaselinePolicy("shadow", env, agents[-1:], seed, 2)]
        for p in policies:
            p.reset(env)
        play_baselines(env, policies, 25)
        jobs.append((env, policies))
    # A fresh interpreter per worker: everything it plays came through pickle.
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        remote = list(pool.map(play_baselines, *zip(*jobs), [120] * len(jobs)))
    local = [play_baselines(env, policies, 120) for env, policies in jobs]
    for (seen_there, (env_there, policies_there)), (seen_here, (env_here, policies_here)) in zip(remote, local):
        assert_same(seen_there, seen_here)
        assert env_there._env == env_here._env
        assert [p._policy for p in policies_there] == [p._policy for p in policies_here]
