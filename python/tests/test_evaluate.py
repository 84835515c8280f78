"""`adversar.evaluate` is the core's evaluation: every team meets the same instantiations, a
trained policy folder plays beside the planners, the figures match what the installed CLI's
`adversar eval --json` prints when one is at hand, and what cannot play is refused before anything
is played."""

from __future__ import annotations

import json
import os
import subprocess

import pytest

import adversar
from conftest import ROOT

CASE_IV = ROOT / "pretrained" / "case_iv"
MAP_A = ROOT / "maps" / "map_a.txt"


def test_planners_and_a_trained_team_meet_the_same_instantiations():
    # The environment observes its local window; case IV reads the paper's observation, so every row
    # plays with that, said in a note.
    env = adversar.parallel_env(map=MAP_A.read_text(), adversaries=1, observation="local")
    reports, notes = adversar.evaluate(env, ["nearest", "frontier", CASE_IV], adversary=CASE_IV, envs=3, cap=3000, seed=4)
    assert [r["cooperative"] for r in reports] == ["nearest", "frontier", str(CASE_IV)]
    assert all(r["oracle"] == reports[0]["oracle"] for r in reports), "the same targets for every team"
    assert all(len(r["flow_times"]) == 3 and r["config"]["cap"] == 3000 for r in reports)
    assert reports[1]["successes"] == 3, "frontier finishes Map A within 3000 steps"
    assert any("Reference observation" in n for n in notes), notes
    again, _ = adversar.evaluate(env, ["nearest"], envs=3, cap=3000, seed=4)
    assert again[0]["flow_times"] == adversar.evaluate(env, "nearest", envs=3, cap=3000, seed=4)[0][0]["flow_times"]


def test_the_cli_gives_the_same_numbers():
    binary = os.environ.get("ADVERSAR_BIN")
    if not binary:
        pytest.skip("ADVERSAR_BIN is not set: no CLI to compare with")
    env = adversar.parallel_env(map=MAP_A.read_text(), adversaries=1)
    ours, _ = adversar.evaluate(env, ["nearest", "frontier"], adversary="shadow", envs=4, cap=2000, seed=9)
    out = subprocess.run(
        [binary, "eval", "--scenario", str(MAP_A), "--adversaries", "1", "--policy", "nearest,frontier",
         "--adversary", "shadow", "--envs", "4", "--cap", "2000", "--seed", "9", "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
    cli = json.loads(out)
    assert [r["flow_times"] for r in ours] == [r["flow_times"] for r in cli]
    assert [r["oracle"] for r in ours] == [r["oracle"] for r in cli]


def test_the_falsifying_adversary_is_the_cores_and_the_clis():
    # At radius 2 every searcher keeps its own copy of the team's knowledge, so the claims count.
    env = adversar.parallel_env(map=MAP_A.read_text(), adversaries=1, comm_radius=2)
    lied, _ = adversar.evaluate(env, ["nearest", "nearest-trusting"], adversary="falsifying", envs=4, cap=3000, seed=2)
    told, _ = adversar.evaluate(env, ["nearest", "nearest-trusting"], adversary="shadow", envs=4, cap=3000, seed=2)
    assert [r["adversary"] for r in lied] == ["shadow", "shadow"], "a falsifier moves as the shadow does"
    assert lied[0]["flow_times"] != told[0]["flow_times"], "the claims mislead the nearest searcher"
    with pytest.raises(ValueError, match="no adversary `kraken`: choose one of shadow, trap, falsifying"):
        adversar.evaluate(env, ["nearest"], adversary="kraken", envs=2, cap=100)


def test_what_cannot_play_is_refused_with_the_reason():
    env = adversar.parallel_env(map=MAP_A.read_text(), adversaries=0)
    with pytest.raises(adversar.AdversarError, match="trained for cooperative agents 1, 2, but agent 3 is cooperative"):
        adversar.evaluate(env, [CASE_IV], envs=2, cap=100)
    two = adversar.parallel_env(map="######\n#1  2#\n#  A #\n######\n")
    with pytest.raises(adversar.AdversarError, match="agent count 3, but scenario `map` has 2"):
        adversar.evaluate(two, [CASE_IV], envs=2, cap=100)
    with pytest.raises(adversar.AdversarError, match="`walk` is not a classical policy"):
        adversar.evaluate(env, ["walk"], envs=2, cap=100)


def test_a_recorded_episode_loads_replayed_and_a_tampered_one_is_refused(tmp_path):
    env = adversar.parallel_env(map=MAP_A.read_text(), adversaries=1)
    reports, _ = adversar.evaluate(env, ["frontier"], envs=2, cap=3000, seed=5, record=1)
    trajectory = reports[0]["trajectory"]
    path = tmp_path / "episode.json"
    path.write_text(json.dumps(trajectory))
    loaded = adversar.load_trajectory(path)
    assert loaded["flow_time"] == reports[0]["flow_times"][1]
    assert len(loaded["positions"]) == len(loaded["actions"]) + 1
    assert loaded["scenario"]["map_inline"] == MAP_A.read_text()
    trajectory["positions"][4][0] = [0, 0]  # a wall: no replay stands there
    path.write_text(json.dumps(trajectory))
    with pytest.raises(adversar.AdversarError, match=r"trajectory field `positions\[4\]\[0\]`: agent 1 replays to"):
        adversar.load_trajectory(path)
    assert adversar.load_trajectory(path, replay=False)["flow_time"] == loaded["flow_time"]
    with pytest.raises(adversar.AdversarError, match="record: instantiation 2"):
        adversar.evaluate(env, ["frontier"], envs=2, cap=30, record=2)
