"""The fixed episode of `tests/tests/trace.rs`, played through Python, hashes to the native constant."""

from __future__ import annotations

import re

from conftest import ROOT

import adversar


def native_constant() -> str:
    """`MAP_A_SEED_7` as the native test (and the wasm test) state it, as 16 hex digits."""
    text = (ROOT / "tests" / "tests" / "trace.rs").read_text()
    found = re.search(r"const MAP_A_SEED_7: u64 = 0x([0-9a-f_]+);", text)
    assert found, "tests/tests/trace.rs no longer states MAP_A_SEED_7"
    return found.group(1).replace("_", "").rjust(16, "0")


def play(seed: int, steps: int) -> str:
    # trace.rs: map_a, agents 1 and 2 cooperative with `nearest`, agent 3 an adversary with
    # `shadow`, the paper's settings but finding every target does not stop the episode; the
    # environment draws from the seed, the policies from streams 1 and 2 of it.
    env = adversar.parallel_env(map="map_a", adversaries=1, seed=seed, stop_when_found=False)
    env.reset(seed=seed)
    coop = adversar.BaselinePolicy("nearest", env, env.possible_agents[:2], seed, 1)
    adversary = adversar.BaselinePolicy("shadow", env, env.possible_agents[2:], seed, 2)
    coop.reset(env)
    adversary.reset(env)
    for _ in range(steps):
        *_, truncations, _ = env.step({**coop.act(env), **adversary.act(env)})
    assert all(truncations.values()) and not env.agents, "the episode is 500 steps long"
    return env.trace_hash


def test_map_a_seed_7_hashes_to_the_native_constant():
    assert play(7, 500) == native_constant()


def test_another_seed_gives_another_trajectory():
    assert play(8, 500) != native_constant()
