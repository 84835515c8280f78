"""`python -m adversar.bench`: env-steps/s through the PettingZoo API and through `VecEnv`, beside
the native `adversar bench env` figure measured in the same run, as ratios.

All three step Map A (2 cooperative agents, 1 adversary, the paper's settings) with uniform random
actions on one thread, in every observation mode. The native figure comes from the `adversar`
binary: `--native PATH`, else `ADVERSAR_BIN`, else `target/release/adversar` under the current
folder, else `adversar` on PATH; without one, the Python figures are printed alone, with one line
saying so.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from . import MAPS, VecEnv, parallel_env

MODES = ["reference", "local", "memory"]


def pettingzoo_steps_per_s(observation: str, steps: int) -> float:
    """Env-steps/s of `parallel_env` with per-agent dictionaries, resetting when an episode ends."""
    env = parallel_env(map="map_a", observation=observation, seed=0)
    env.reset(seed=0)
    actions = np.random.default_rng(0).integers(env.n_actions, size=(steps, len(env.possible_agents)))
    agents = env.possible_agents
    start = time.perf_counter()
    for row in actions:
        if not env.agents:
            env.reset()
        env.step(dict(zip(agents, row.tolist())))
    return steps / (time.perf_counter() - start)


def vec_steps_per_s(observation: str, calls: int, num_envs: int) -> float:
    """Env-steps/s of `VecEnv`: `num_envs` environment steps per call, arrays in and out."""
    envs = VecEnv(num_envs, map="map_a", observation=observation, seed=0)
    envs.reset()
    actions = np.random.default_rng(0).integers(envs.n_actions, size=(calls, num_envs, envs.n_agents))
    start = time.perf_counter()
    for a in actions:
        envs.step(a)
    return calls * num_envs / (time.perf_counter() - start)


def native_binary(given: str | None) -> str | None:
    """The `adversar` CLI to measure the native figure with, or None."""
    for candidate in (given, os.environ.get("ADVERSAR_BIN"), "target/release/adversar"):
        if candidate and Path(candidate).is_file():
            return candidate
    return shutil.which("adversar")


def native_steps_per_s(binary: str, steps: int) -> dict[str, float]:
    """`adversar bench env --json` on the same map: env-steps/s per observation mode."""
    with tempfile.TemporaryDirectory() as tmp:
        map_path = Path(tmp) / "map_a.txt"
        map_path.write_text(MAPS["map_a"])
        cmd = [binary, "bench", "env", "--map", str(map_path), "--steps", str(steps), "--json"]
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return {row["observation"]: row["steps_per_s"] for row in json.loads(out)["results"]}


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m adversar.bench", description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="PettingZoo API steps per mode")
    parser.add_argument("--calls", type=int, default=5_000, help="VecEnv.step calls per mode")
    parser.add_argument("--num-envs", type=int, default=16, help="environments per VecEnv call")
    parser.add_argument("--native-steps", type=int, default=1_000_000, help="steps of the native benchmark")
    parser.add_argument("--native", help="path of the adversar binary (else ADVERSAR_BIN, target/release/adversar, PATH)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args()

    binary = native_binary(args.native)
    native = native_steps_per_s(binary, args.native_steps) if binary else {}
    rows = []
    for mode in MODES:
        pz = pettingzoo_steps_per_s(mode, args.steps)
        vec = vec_steps_per_s(mode, args.calls, args.num_envs)
        nat = native.get(mode)
        rows.append({
            "observation": mode,
            "native_steps_per_s": nat,
            "pettingzoo_steps_per_s": pz,
            "vec_steps_per_s": vec,
            "pettingzoo_to_native": pz / nat if nat else None,
            "vec_to_native": vec / nat if nat else None,
            "vec_to_pettingzoo": vec / pz,
        })
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    print(f"bench: map_a (3 agents), random actions, one thread; VecEnv {args.num_envs} envs per call")
    if not binary:
        print("native: no adversar binary (cargo build --release -p adversar-cli, or set ADVERSAR_BIN); ratios left out")
    print(f"{'obs':<10} {'native/s':>12} {'PettingZoo/s':>13} {'x native':>9} {'VecEnv/s':>12} {'x native':>9} {'Vec/PZ':>7}")
    for r in rows:
        nat = f"{r['native_steps_per_s']:12.0f}" if r["native_steps_per_s"] else f"{'-':>12}"
        pzr = f"{r['pettingzoo_to_native']:9.4f}" if r["pettingzoo_to_native"] else f"{'-':>9}"
        vr = f"{r['vec_to_native']:9.3f}" if r["vec_to_native"] else f"{'-':>9}"
        print(
            f"{r['observation']:<10} {nat} {r['pettingzoo_steps_per_s']:13.0f} {pzr} "
            f"{r['vec_steps_per_s']:12.0f} {vr} {r['vec_to_pettingzoo']:6.1f}x"
        )


if __name__ == "__main__":
    main()
