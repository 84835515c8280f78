"""A CleanRL-style loop on the fast path: independent tabular Q-learners, one per agent, on `VecEnv`.

Read top to bottom like CleanRL: arguments, the environments, the loop (act, step, learn, log).
The asserts check what a learner relies on: shapes and dtypes, team rewards that agree with the
cells the observations show, and episodes that end on time and start again from the start cells.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import adversar


@dataclass
class Args:
    num_envs: int = 8  # parallel environments in the one VecEnv
    total_steps: int = 400  # vector steps (num_envs env-steps each)
    episode_length: int = 40  # the coverage reward runs every episode to its length
    learning_rate: float = 0.5
    gamma: float = 0.9
    epsilon: float = 0.2  # exploration of the epsilon-greedy policy
    seed: int = 0


def cells(obs: np.ndarray, n_targets: int, rows: int, cols: int) -> np.ndarray:
    """Each agent's `(row, col)` from the reference observation's normalised position."""
    k = 4 + 5 + n_targets
    return np.rint(obs[..., k : k + 2] * [rows, cols]).astype(np.int64)


def test_independent_q_learners_run_through_the_batched_env():
    args = Args()
    rows, cols, n_targets = 20, 20, 2
    envs = adversar.VecEnv(
        args.num_envs, map="training_room", reward="coverage", observation="reference", seed=args.seed,
        episode_length=args.episode_length,
    )
    rng = np.random.default_rng(args.seed)
    n, agents, actions_n = envs.num_envs, envs.n_agents, envs.n_actions
    coop = np.array([r == "cooperative" for r in envs.roles])
    qf = np.zeros((agents, rows * cols, actions_n))  # one table per agent: independent learners

    obs = envs.reset()
    assert obs.shape == (n, agents, envs.obs_dim) and obs.dtype == np.float32
    starts = cells(obs, n_targets, rows, cols)
    visited = [{tuple(c) for c in starts[e][coop]} for e in range(n)]
    episodic_return = np.zeros((n, agents))
    returns, finished = [], 0

    for step in range(1, args.total_steps + 1):
        state = cells(obs, n_targets, rows, cols) @ [cols, 1]  # (n, agents) cell indices
        greedy = qf[np.arange(agents), state].argmax(-1)
        explore = rng.random((n, agents)) < args.epsilon
        actions = np.where(explore, rng.integers(actions_n, size=(n, agents)), greedy)

        out = envs.step(actions)
        assert out.rewards.shape == (n, agents) and out.rewards.dtype == np.float32
        done = out.terminated | out.truncated
        assert not out.terminated.any(), "the coverage reward never stops an episode early"
        assert np.array_equal(done, np.full(n, step % args.episode_length == 0))
        # Eq. 5: the team reward, the same for every cooperative agent, counts newly covered cells.
        next_obs = np.where(done[:, None, None], out.final_obs, out.obs)
        here = cells(next_obs, n_targets, rows, cols)
        for e in range(n):
            new = {tuple(c) for c in here[e][coop]} - visited[e]
            visited[e] |= new
            assert np.all(out.rewards[e][coop] == len(new)), (step, e, out.rewards[e], new)

        # Q-learning on each agent's own reward; an episode cut at its length still bootstraps.
        next_state = here @ [cols, 1]
        target = out.rewards + args.gamma * qf[np.arange(agents), next_state].max(-1)
        taken = qf[np.arange(agents), state, actions]
        qf[np.arange(agents), state, actions] = taken + args.learning_rate * (target - taken)

        episodic_return += out.rewards
        for e in np.flatnonzero(done):
            assert out.lengths[e] == args.episode_length
            # charts/episodic_return: the team's return is the cells it covered beyond its starts.
            assert episodic_return[e][coop][0] == len(visited[e]) - coop.sum()
            returns.append(episodic_return[e][coop][0])
            episodic_return[e] = 0
            finished += 1
            fresh = cells(out.obs[e], n_targets, rows, cols)
            assert np.array_equal(fresh, starts[e]), "a reset puts the agents back on their starts"
            visited[e] = {tuple(c) for c in fresh[coop]}
        assert np.all(out.lengths == (step - 1) % args.episode_length + 1)
        obs = out.obs.copy()

    assert finished == n * args.total_steps // args.episode_length
    assert len(returns) == finished and min(returns) > 0
    assert np.count_nonzero(qf[coop]) > 0, "the cooperative learners' tables were updated"
