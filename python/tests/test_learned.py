"""Trained policy folders drive agents from Python: the shared searcher plays teams of any size
with its own adversary, and a policy that cannot play an environment is refused with the reason."""

from __future__ import annotations

import pytest

import adversar
from conftest import ROOT

SHARED = ROOT / "pretrained" / "shared"
GENERAL = ROOT / "pretrained" / "general"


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
    assert flow is not None and flow > 0, f"{searchers} searchers did not find the target"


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
