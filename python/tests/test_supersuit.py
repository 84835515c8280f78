"""The path PettingZoo's tutorials teach, without torch: SuperSuit turns the environment into a vector
of its agents (`pettingzoo_env_to_vec_env_v1`), copies it (`concat_vec_envs_v1`, which pickles it,
in this process and in worker processes), and a learner with one shared policy trains on it.

The learner is CleanRL-shaped and NumPy-only: a linear softmax policy shared by the searchers and a
linear value, one-step actor-critic, on the coverage reward (Eq. 5) of a small room.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import supersuit as ss

import adversar

#: A small room: two searchers (1, 2) and two targets behind half walls.
ROOM = """\
#########
#   #   #
# A   B #
#   #   #
##  #  ##
#       #
#  1 2  #
#########
"""


def searchers(seed: int = 0, **settings) -> adversar.AdversarEnv:
    """The room with searchers only (every agent shares one observation and action space)."""
    return adversar.parallel_env(map=ROOM, adversaries=0, observation="memory", seed=seed, **settings)


def vector(copies: int, num_cpus: int = 0, **settings):
    """SuperSuit's gymnasium vector: `copies` pickled copies of the environment, each agent a row."""
    return ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(searchers(**settings)), copies, num_cpus=num_cpus, base_class="gymnasium")


def test_the_copies_are_independent_environments_seeded_apart():
    copies, steps = 3, 90
    venv = vector(copies, targets={"mode": "random"}, episode_length=40)
    singles = [searchers(targets={"mode": "random"}, episode_length=40) for _ in range(copies)]
    obs, _ = venv.reset(seed=10)
    agents = singles[0].possible_agents
    for k, env in enumerate(singles):
        first, _ = env.reset(seed=10 + k)  # SuperSuit reseeds copy k with seed + k
        np.testing.assert_array_equal(obs[2 * k : 2 * k + 2], np.stack([first[a] for a in agents]))
    assert len({env.targets()[0] for env in singles}) > 1, "the seeds drew different targets"
    actions = np.random.default_rng(0).integers(4, size=(steps, 2 * copies))
    resets = 0
    for t in range(steps):
        obs, rewards, terminations, truncations, _ = venv.step(actions[t])
        for k, env in enumerate(singles):
            o, r, _, trunc, _ = env.step(dict(zip(agents, actions[t, 2 * k : 2 * k + 2].tolist())))
            np.testing.assert_array_equal(rewards[2 * k : 2 * k + 2], [r[a] for a in agents])
            assert list(truncations[2 * k : 2 * k + 2]) == [trunc[a] for a in agents]
            if not env.agents:  # SuperSuit resets a finished copy at once, continuing its stream
                o, _ = env.reset()
                resets += 1
            np.testing.assert_array_equal(obs[2 * k : 2 * k + 2], np.stack([o[a] for a in agents]))
    assert resets >= 2 * copies, "every copy played on past the end of two episodes at least"


def test_worker_processes_step_the_copies_as_this_process_does():
    # num_cpus=2 sends the copies to worker processes through cloudpickle: the path that used to fail.
    # One copy per process, since SuperSuit seeds process i with seed + i and then its copy j with
    # that + j: with one copy each, copy k gets seed + k as in this process.
    here, there = vector(2, num_cpus=0, random_transition=0.2), vector(2, num_cpus=2, random_transition=0.2)
    try:
        np.testing.assert_array_equal(here.reset(seed=3)[0], there.reset(seed=3)[0])
        for a in np.random.default_rng(1).integers(4, size=(120, 4)):
            for x, y in zip(here.step(a)[:4], there.step(a)[:4]):
                np.testing.assert_array_equal(x, y)
    finally:
        there.close()


@dataclass
class Args:
    copies: int = 3  # environment copies in SuperSuit's vector (two searchers each)
    episode_length: int = 30
    train_steps: int = 2_010  # vector steps of learning (67 whole episodes)
    eval_steps: int = 300  # vector steps of evaluation, for the learned and for the random policy
    learning_rate: float = 0.01
    gamma: float = 0.9
    seed: int = 0


def test_one_shared_linear_policy_learns_to_cover_the_room_through_supersuit():
    args = Args()
    venv = vector(args.copies, reward="coverage", episode_length=args.episode_length)
    rng = np.random.default_rng(args.seed)
    n, d, n_actions = venv.num_envs, venv.observation_space.shape[0], venv.action_space.n
    assert n == 2 * args.copies
    policy_w, value_w = np.zeros((d, n_actions)), np.zeros(d)  # one policy for every searcher

    def probs(obs):
        logits = obs @ policy_w
        e = np.exp(logits - logits.max(1, keepdims=True))
        return e / e.sum(1, keepdims=True)

    def run(steps, learn, random):
        """`steps` vector steps; the returns of the episodes that ended (each searcher's team reward)."""
        nonlocal obs, policy_w, value_w
        episodic_return, returns = np.zeros(n), []
        for _ in range(steps):
            p = np.full((n, n_actions), 1 / n_actions) if random else probs(obs)
            actions = (p.cumsum(1) > rng.random((n, 1))).argmax(1)
            next_obs, rewards, terminations, truncations, infos = venv.step(actions)
            assert next_obs.shape == (n, d) and rewards.shape == (n,) and np.isfinite(next_obs).all()
            done = (terminations | truncations).astype(bool)  # SuperSuit's flags are uint8
            bootstrap = next_obs.copy()
            for i in np.flatnonzero(done):
                bootstrap[i] = infos[i]["terminal_observation"]
            if learn:
                # One-step actor-critic; an episode cut at its length still bootstraps.
                td_error = rewards + args.gamma * (bootstrap @ value_w) * (1 - terminations) - obs @ value_w
                value_w += args.learning_rate * obs.T @ td_error
                policy_w += args.learning_rate * obs.T @ (td_error[:, None] * (np.eye(n_actions)[actions] - p))
            episodic_return += rewards
            returns += list(episodic_return[done])
            episodic_return[done] = 0
            obs = next_obs
        return np.array(returns)

    obs, _ = venv.reset(seed=args.seed)
    random_returns = run(args.eval_steps, learn=False, random=True)
    run(args.train_steps, learn=True, random=False)
    learned_returns = run(args.eval_steps, learn=False, random=False)
    assert np.isfinite(policy_w).all() and np.abs(policy_w).max() > 0
    # Both searchers of a copy get the team's reward, the cells first covered; every copy finished
    # its episodes (30 steps) in step.
    assert len(random_returns) == len(learned_returns) == n * (args.eval_steps // args.episode_length)
    assert learned_returns.mean() > 1.5 * random_returns.mean(), (learned_returns.mean(), random_returns.mean())
