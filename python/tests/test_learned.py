"""Trained policy folders drive agents from Python: the shared searcher plays teams of any size
with its own adversary, and a policy that cannot play an environment is refused with the reason."""

from __future__ import annotations

import pytest

import adversar
from conftest import ROOT

SHARED = ROOT / "pretrained" / "shared"
GENERAL = ROOT / "pretrained" / "general"
GOAL = ROOT / "pretrained" / "goal"


def play(env, policies, cap=600):
    """One episode with `policies` acting for their agents; the flow time or None."""
    env.reset(seed=3)
    for p in policies:
        p.reset(env)
    for _ in range(cap):
        actions = {}
        for p in policies:
            actions.update(p.act(env))
        _, _, terminations, truncations, infos = env.step(actions)
        if any(terminations.values()) or any(truncations.values()):
            break
    return next(iter(infos.values()))["flow_time"]


@pytest.mark.parametrize("searchers, adversaries", [(1, 0), (3, 1), (4, 2)])
def test_the_shared_searcher_plays_any_team(searchers, adversaries):
    text = adversar.generate_map(11, rows=14, cols=14, agents=searchers + adversaries, targets=1)
    # Its adversary learned with the trapping adversary's aim in its pursuit slots.
    env = adversar.parallel_env(map=text, adversaries=adversaries, observation="channels", stop_when_found=True, trap_aim=True)
    agents = env.possible_agents
    coop = adversar.LearnedPolicy(SHARED, env, agents[:searchers], "cooperative", seed=0, stream=1)
    policies = [coop]
    if adversaries:
        policies.append(adversar.LearnedPolicy(SHARED, env, agents[searchers:], "adversary", seed=0, stream=2))
    flow = play(env, policies)
    assert flow is not None, f"{searchers} searchers did not find the target within 600 steps"
    # No team finds a target sooner than its nearest searcher could walk there.
    assert flow >= nearest_walk(text, searchers), f"flow time {flow} below the shortest walk"


@pytest.mark.parametrize("searchers, adversaries", [(1, 0), (2, 1), (4, 2)])
def test_the_goal_searcher_plays_any_team_and_refuses_the_adversaries(searchers, adversaries):
    text = adversar.generate_map(12, rows=16, cols=16, agents=searchers + adversaries, targets=1)
    env = adversar.parallel_env(map=text, adversaries=adversaries, stop_when_found=True)
    agents = env.possible_agents

    def policies():
        out = [adversar.LearnedPolicy(GOAL, env, agents[:searchers], "cooperative", seed=0, stream=1)]
        if adversaries:
            out.append(adversar.BaselinePolicy("shadow", env, agents[searchers:], seed=0, stream=2))
        return out

    flow = play(env, policies(), cap=2000)
    assert flow is not None, f"{searchers} goal searchers did not find the target within 2000 steps"
    assert flow >= nearest_walk(text, searchers), f"flow time {flow} below the shortest walk"
    assert play(env, policies(), cap=2000) == flow, "one seed, one episode"
    if adversaries:
        with pytest.raises(ValueError, match="plays the searchers"):
            adversar.LearnedPolicy(GOAL, env, agents[searchers:], "adversary")


def nearest_walk(text, searchers):
    """The fewest steps from any of the first `searchers` start digits to target A, by breadth-first search."""
    grid = text.splitlines()
    cells = {(r, c): ch for r, row in enumerate(grid) for c, ch in enumerate(row)}
    frontier = [p for p, ch in cells.items() if ch.isdigit() and 1 <= int(ch) <= searchers]
    seen, steps = set(frontier), 0
    while frontier:
        if any(cells[p] == "A" for p in frontier):
            return steps
        steps += 1
        frontier = [q for (r, c) in frontier for q in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1))
                    if cells.get(q, "#") != "#" and q not in seen and not seen.add(q)]
    raise AssertionError("target A is unreachable")


def test_a_policy_that_cannot_play_the_environment_is_refused_with_the_reason():
    text = adversar.generate_map(11, rows=14, cols=14, agents=4, targets=1)
    env = adversar.parallel_env(map=text, adversaries=0, observation="memory")
    with pytest.raises(adversar.AdversarError, match="agent count"):
        adversar.LearnedPolicy(GENERAL, env, env.possible_agents, "cooperative")
    with pytest.raises(adversar.AdversarError, match="observation mode Channels"):
        adversar.LearnedPolicy(SHARED, env, env.possible_agents, "cooperative")
    channels = adversar.parallel_env(map=text, adversaries=1, observation="channels")
    with pytest.raises(adversar.AdversarError, match="is not on the adversary side"):
        adversar.LearnedPolicy(SHARED, channels, channels.possible_agents[:1], "adversary")
    with pytest.raises(adversar.AdversarError, match="trap_aim"):
        adversar.LearnedPolicy(SHARED, channels, channels.possible_agents[-1:], "adversary")
