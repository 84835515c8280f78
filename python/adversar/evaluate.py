"""Flow-time evaluation of team policies on an environment's scenario: the core's one evaluation,
the same numbers `adversar eval --json` and the page's Evaluate give for the same scenario,
policies, seed and cap."""

from __future__ import annotations

import json
from pathlib import Path

from . import _adversar
from .parallel import AdversarEnv


def _side(policy):
    """A classical policy's name as it is; a trained policy folder as (name, manifest, weights)."""
    folder = Path(policy)
    if (folder / "manifest.json").is_file():
        return (str(policy), (folder / "manifest.json").read_text(), (folder / "policy.safetensors").read_bytes())
    return str(policy)


def evaluate(env: AdversarEnv, policies, adversary="shadow", envs: int = 12, cap: int = 18_000, seed: int = 0, record=None):
    """Plays every team policy of `policies` (classical names such as `"nearest"` and `"frontier"`,
    or trained policy folders) against `adversary` (a classical adversary such as `"shadow"`,
    `"trap"` or `"falsifying"`, which shadows and claims every cell it stands on as visited, or a
    trained policy folder) on `envs` seeded instantiations of `env`'s scenario, each capped at
    `cap` steps, with the team as `env` draws it.

    Returns `(reports, notes)`: one dict per policy with the fields of `adversar eval --json`
    (`flow_times`, `successes`, `mean_all`, `oracle`, ...) and what was changed to let a trained
    policy play (its observation, in words). A policy that cannot play is refused with the reason
    before anything is played.
    """
    if isinstance(policies, (str, Path)):
        policies = [policies]
    reports, notes = _adversar.evaluate(env._env, [_side(p) for p in policies], _side(adversary), envs, cap, seed, record)
    return json.loads(reports), notes


def load_trajectory(path, replay: bool = True) -> dict:
    """Reads a trajectory file (`adversar-trajectory/1`, as `adversar eval --record N --trajectory
    FILE` writes it and the page exports it): the scenario (a scenario file with its map inline),
    `env_seed`, every step's `actions` and `positions`, the `targets`, `found_at` and `flow_time`.

    With `replay` (the default) the core plays it again from its scenario, seed and actions and
    checks every step, every find and the flow time; a file that does not replay raises
    `AdversarError` naming the step and the agent.
    """
    text, _ = _adversar.load_trajectory(Path(path).read_text(), replay)
    return json.loads(text)
