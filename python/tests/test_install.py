"""The tests run against the wheel a user installs: `adversar` comes from the environment's
site-packages, not from the checkout's `python/adversar`, and it imports and plays an episode from a
folder outside the checkout."""

from __future__ import annotations

import subprocess
import sys
import sysconfig
from pathlib import Path

from conftest import ROOT

import adversar

#: What a user runs first: import, one episode of the core's baselines, its flow time.
EPISODE = """
import adversar
env = adversar.parallel_env(map="map_a", seed=0)
env.reset(seed=0)
agents = env.possible_agents
coop = adversar.BaselinePolicy("nearest", env, agents[:2], 0, 1)
adversary = adversar.BaselinePolicy("shadow", env, agents[2:], 0, 2)
coop.reset(env)
adversary.reset(env)
while env.agents:
    *_, infos = env.step({**coop.act(env), **adversary.act(env)})
print(adversar.__file__)
print(infos["cooperative_0"]["flow_time"])
"""


def site_packages() -> set[Path]:
    paths = sysconfig.get_paths()
    return {Path(paths["purelib"]).resolve(), Path(paths["platlib"]).resolve()}


def test_the_package_under_test_is_the_installed_wheel():
    where = Path(adversar.__file__).resolve()
    assert any(where.is_relative_to(site) for site in site_packages()), where
    assert not where.is_relative_to(ROOT / "python"), f"{where} is the checkout's source folder"
    assert Path(adversar._adversar.__file__).resolve().parent == where.parent, "the extension sits beside it"


def test_import_and_an_episode_work_from_a_folder_outside_the_checkout(tmp_path):
    assert not tmp_path.resolve().is_relative_to(ROOT)
    # Isolated mode: neither PYTHONPATH nor the current folder is on the path, only the environment.
    run = subprocess.run([sys.executable, "-I", "-c", EPISODE], cwd=tmp_path, capture_output=True, text=True, check=True)
    file, flow_time = run.stdout.split()
    assert any(Path(file).resolve().is_relative_to(site) for site in site_packages()), file
    # Nearest unvisited finds both of Map A's targets well within the 500 steps.
    assert 0 < int(flow_time) < 500
