"""Trains one PPO policy shared by every searcher with Stable-Baselines3, through SuperSuit's vector
environment as PettingZoo's own tutorials do, then compares its mean flow time with a random policy
and the core's nearest-unvisited planner on fresh episodes.

Torch, Stable-Baselines3 and SuperSuit are not dependencies of adversar (the tests run the same
SuperSuit path with a NumPy learner); in a virtual environment with adversar installed:

    pip install torch stable-baselines3 supersuit
    python python/examples/train_ppo_supersuit.py --steps 50000

SuperSuit makes each searcher one row of a vector environment (`pettingzoo_env_to_vec_env_v1`,
which needs every agent to share one observation and action space: so searchers only, no
adversary) and copies the environment with cloudpickle into `--copies` copies spread over
`--num-cpus` worker processes (`concat_vec_envs_v1`). The searchers learn on the coverage reward
(Eq. 5: cells the team covers first) with the map-general memory observation; flow time, the steps
until every target is found, is what the evaluation measures, with targets drawn at random.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import supersuit as ss
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.utils import set_random_seed

import adversar


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=50_000, help="PPO's total timesteps (one per searcher per step)")
    parser.add_argument(
        "--map",
        help="a map name (training_room, map_a, map_b), path or text; default: a 10x10 room from "
        "adversar.generate_map(seed, rows=10, cols=10, agents=2)",
    )
    parser.add_argument("--episode-length", type=int, default=100, help="steps per episode")
    parser.add_argument("--copies", type=int, default=4, help="environment copies in SuperSuit's vector")
    parser.add_argument(
        "--num-cpus",
        type=int,
        default=4,
        help="worker processes the copies run in (0: this one); SuperSuit seeds process i with seed + i and "
        "its copy j with that + j, so only one copy per process (or 0) gives every copy its own seed",
    )
    parser.add_argument("--episodes", type=int, default=50, help="evaluation episodes per policy")
    parser.add_argument("--deterministic", action="store_true", help="evaluate PPO's most probable action, not a sample")
    parser.add_argument("--torch-threads", type=int, default=1, help="torch's CPU threads")
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args()


def searchers(args: argparse.Namespace, map_text: str, **settings) -> adversar.AdversarEnv:
    """The scenario: every start digit a searcher, random targets, the memory observation."""
    return adversar.parallel_env(
        map=map_text,
        adversaries=0,
        observation="memory",
        seed=args.seed,
        episode_length=args.episode_length,
        targets={"mode": "random"},
        **settings,
    )


def train(args: argparse.Namespace, map_text: str) -> PPO:
    """PettingZoo's tutorial path: one shared MLP policy for every searcher of every copy."""
    env = searchers(args, map_text, reward="coverage")
    env.reset(seed=args.seed)
    env = ss.pettingzoo_env_to_vec_env_v1(env)
    env = ss.concat_vec_envs_v1(env, args.copies, num_cpus=args.num_cpus, base_class="stable_baselines3")
    try:
        # The copies are pickled from one environment, so they share its stream until reseeded;
        # SB3's own reset passes no seed, and its `seed=` reaches a method SuperSuit's vector lacks.
        env.venv.reset(seed=args.seed)
        set_random_seed(args.seed)
        # Short rollouts (128 steps x every searcher of every copy), so a small budget gives many updates.
        model = PPO("MlpPolicy", env, n_steps=128, batch_size=256, n_epochs=4, learning_rate=1e-3, verbose=0)
        start = time.perf_counter()
        model.learn(total_timesteps=args.steps)
        took = time.perf_counter() - start
    finally:
        env.close()
    print(f"trained PPO for {model.num_timesteps} timesteps ({env.num_envs} searcher rows) in {took:.1f} s, {model.num_timesteps / took:.0f} steps/s")
    return model


def flow_times(args: argparse.Namespace, map_text: str, choose) -> tuple[np.ndarray, int]:
    """Each evaluation episode's flow time (the episode length where not every target was found),
    and how many episodes found every target.

    `choose(env, obs)` gives every live agent's action; episode `i` is seeded `10_000 + i`, the
    same for every policy, and stops when every target is found.
    """
    out, found = [], 0
    for episode in range(args.episodes):
        env = searchers(args, map_text, reward="coverage", stop_when_found=True)
        obs, _ = env.reset(seed=10_000 + episode)
        choose.reset(env, episode)
        flow_time = None
        while env.agents:
            obs, _, _, _, infos = env.step(choose(env, obs))
            flow_time = next(iter(infos.values()))["flow_time"]
        out.append(args.episode_length if flow_time is None else flow_time)
        found += flow_time is not None
    return np.array(out), found


class Learned:
    """The trained PPO policy acting for every searcher from its own observation."""

    def __init__(self, model: PPO, deterministic: bool):
        self.model, self.deterministic = model, deterministic

    def reset(self, env, episode):
        pass

    def __call__(self, env, obs):
        actions, _ = self.model.predict(np.stack([obs[a] for a in env.agents]), deterministic=self.deterministic)
        return dict(zip(env.agents, actions.tolist()))


class Random:
    """Uniform random moves."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def reset(self, env, episode):
        pass

    def __call__(self, env, obs):
        return {a: int(self.rng.integers(env.n_actions)) for a in env.agents}


class Nearest:
    """The core's nearest-unvisited planner for every searcher (a classical reference)."""

    def reset(self, env, episode):
        self.policy = adversar.BaselinePolicy("nearest", env, env.possible_agents, episode, 1)
        self.policy.reset(env)

    def __call__(self, env, obs):
        return self.policy.act(env)


def main() -> None:
    args = parse_args()
    torch.set_num_threads(args.torch_threads)
    map_text = args.map or adversar.generate_map(args.seed, rows=10, cols=10, agents=2)
    print(f"map ({'given' if args.map else f'generate_map({args.seed}, rows=10, cols=10, agents=2)'}):")
    print(map_text, end="")
    model = train(args, map_text)
    mode = "most probable action" if args.deterministic else "sampled actions"
    print(f"flow time over {args.episodes} episodes (random targets; not found within {args.episode_length} steps counts {args.episode_length}):")
    for name, choose in [(f"PPO, shared ({mode})", Learned(model, args.deterministic)), ("random", Random(args.seed)), ("nearest unvisited", Nearest())]:
        times, found = flow_times(args, map_text, choose)
        print(f"  {name:<34} mean {times.mean():6.1f}  median {np.median(times):5.1f}  all found in {found}/{args.episodes}")


if __name__ == "__main__":
    main()
