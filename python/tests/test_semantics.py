"""Rewards, flow time, state, the batched path and errors through Python are the core's.

The rewards are recomputed here from the paper (Table I, Eq. 4, Eqs. 5 and 6) out of the
positions and targets the environment reports, independently of the Rust code.
"""

from __future__ import annotations

import numpy as np
import pytest

import adversar

#: Table I.
TIME_PENALTY, FIND, COMPLETE, FAIL, ADV_TIME = -0.1, 10.0, 10.0, -10.0, 0.1


def random_actions(n_agents, steps, seed=0):
    return np.random.default_rng(seed).integers(4, size=(steps, n_agents))


def test_baseline_rewards_and_flow_time_follow_table_i_and_eq_4():
    # No random transitions, so the agents go where the actions say and the test can predict finds.
    env = adversar.parallel_env(map="training_room", seed=3, random_transition=0.0)
    env.reset(seed=3)
    rows, cols = 20, 20
    coop = [a for a in env.possible_agents if env.roles[a] == "cooperative"]
    adv = [a for a in env.possible_agents if env.roles[a] == "adversary"]
    targets = env.targets()
    found_at = [None] * len(targets)
    steps = 0
    for row in random_actions(3, 500, seed=4):
        if not env.agents:
            break
        _, rewards, terminations, truncations, infos = env.step(dict(zip(env.possible_agents, row)))
        steps += 1
        positions = dict(zip(env.possible_agents, env.positions()))
        newly = 0
        for m, t in enumerate(targets):
            if found_at[m] is None and any(positions[a] == t for a in coop):
                found_at[m], newly = steps, newly + 1
        complete = all(f is not None for f in found_at)
        expected_coop = TIME_PENALTY + FIND * newly
        if complete and newly:
            expected_coop += COMPLETE
        elif not complete and steps == 500:
            expected_coop += FAIL
        # Eq. 4 over the still-missing targets, alpha = K / (N_c (L + W)) with K = 1.
        missing = [t for t, f in zip(targets, found_at) if f is None]
        distance = sum(abs(positions[a][0] - t[0]) + abs(positions[a][1] - t[1]) for a in coop for t in missing)
        expected_adv = ADV_TIME + distance / (len(coop) * (rows + cols))
        for a in coop:
            assert rewards[a] == pytest.approx(expected_coop, abs=1e-5)
        for a in adv:
            assert rewards[a] == pytest.approx(expected_adv, abs=1e-5)
        assert all(i["t"] == steps for i in infos.values())
        flow_time = max(found_at) if complete else None
        assert all(i["flow_time"] == flow_time for i in infos.values())
        assert all(v == complete for v in terminations.values())
    assert steps == 500 or all(f is not None for f in found_at)


def test_coverage_rewards_follow_eqs_5_and_6():
    env = adversar.parallel_env(map="map_a", reward="coverage", seed=1, random_transition=0.0, episode_length=300)
    env.reset(seed=1)
    coop = [a for a in env.possible_agents if env.roles[a] == "cooperative"]
    visits: dict[tuple[int, int], int] = {}
    for a, p in zip(env.possible_agents, env.positions()):
        if a in coop:
            visits[p] = visits.get(p, 0) + 1
    total_new = 0
    for row in random_actions(3, 300, seed=2):
        _, rewards, terminations, truncations, _ = env.step(dict(zip(env.possible_agents, row)))
        cells = [p for a, p in zip(env.possible_agents, env.positions()) if a in coop]
        for p in cells:
            visits[p] = visits.get(p, 0) + 1
        new = sum(visits[p] == 1 for p in cells)
        redundant = sum(visits[p] > 1 for p in cells)
        total_new += new
        assert all(rewards[a] == new for a in coop)
        assert rewards["adversary_2"] == redundant
        assert not any(terminations.values()), "the coverage reward never stops an episode early"
    assert all(truncations.values()) and not env.agents
    assert 0 < total_new < 400


def test_the_reference_state_is_the_critics_layout():
    env = adversar.parallel_env(map="map_a", observation="reference", seed=0)
    env.reset(seed=0)
    state = env.state()
    n, m, rows, cols = 3, 2, 20, 20
    assert state.shape == env.state_space.shape == ((4 + 5 + m + rows + cols) * n,)
    one_hot = state[(4 + 5 + m) * n :].reshape(n, rows + cols)
    for (r, c), line in zip(env.positions(), one_hot):
        assert line[r] == 1.0 and line[rows + c] == 1.0 and line.sum() == 2.0


@pytest.mark.parametrize("observation", ["reference", "memory"])
def test_the_batched_path_steps_the_same_environments(observation):
    n, seed, steps = 3, 9, 700
    vec = adversar.VecEnv(n, map="map_a", observation=observation, seed=seed, episode_length=250)
    singles = [
        adversar.parallel_env(map="map_a", observation=observation, seed=adversar.stream_seed(seed, e), episode_length=250)
        for e in range(n)
    ]
    obs = vec.reset()
    for e, env in enumerate(singles):
        first, _ = env.reset()
        np.testing.assert_array_equal(obs[e], np.stack(list(first.values())))
    actions = np.random.default_rng(5).integers(4, size=(steps, n, 3))
    for t in range(steps):
        out = vec.step(actions[t])
        for e, env in enumerate(singles):
            o, r, term, trunc, infos = env.step(dict(zip(env.possible_agents, actions[t, e])))
            np.testing.assert_array_equal(out.rewards[e], np.array(list(r.values()), np.float32))
            done = any(term.values()) or any(trunc.values())
            assert (bool(out.terminated[e]), bool(out.truncated[e])) == (any(term.values()), any(trunc.values()))
            flow = infos["cooperative_0"]["flow_time"]
            assert out.flow_time[e] == (-1 if flow is None else flow)
            if done:
                np.testing.assert_array_equal(out.final_obs[e], np.stack(list(o.values())))
                o, _ = env.reset()
            np.testing.assert_array_equal(out.obs[e], np.stack(list(o.values())))
    assert vec.state().shape == (n, vec.state_dim)


def test_core_errors_arrive_with_the_cores_messages():
    with pytest.raises(adversar.AdversarError) as bad_map:
        adversar.parallel_env(map="#####\n#1 x#\n#####\n")
    assert str(bad_map.value) == (
        "invalid map:\n  row 1, column 3: unknown character 'x' (use '#' wall, ' ' floor, '1'-'9' agents, 'A'-'H' targets)"
    )
    assert bad_map.value.cells == [
        (1, 3, "unknown character 'x' (use '#' wall, ' ' floor, '1'-'9' agents, 'A'-'H' targets)")
    ]
    with pytest.raises(adversar.AdversarError, match=r"^scenario field `env.reward`: got the string \"speed\""):
        adversar.parallel_env(map="map_a", reward="speed")
    with pytest.raises(adversar.AdversarError, match="^scenario field `roles`: 3 adversaries leave no cooperative agent of 3$"):
        adversar.parallel_env(map="map_a", adversaries=3)
    env = adversar.parallel_env(map="map_a")
    env.reset()
    with pytest.raises(adversar.AdversarError, match="^actions: agent 1: action 4 is not below 4$"):
        env.step({"cooperative_0": 0, "cooperative_1": 4, "adversary_2": 0})
    vec = adversar.VecEnv(2, map="map_a")
    vec.reset()
    with pytest.raises(adversar.AdversarError, match="^actions: env 1: agent 2: action -1 is not below 4$"):
        vec.step(np.array([[0, 0, 0], [0, 0, -1]]))
    with pytest.raises(adversar.AdversarError, match=r"^actions: shape \[2, 2\], expected \[2, 3\]$"):
        vec.step(np.zeros((2, 2), int))


def test_a_scenario_file_is_read_with_its_map(tmp_path):
    (tmp_path / "room.txt").write_text(adversar.MAPS["map_b"])
    (tmp_path / "s.toml").write_text(
        'map = "room.txt"\nroles = ["cooperative", "adversary", "adversary"]\nseed = 4\n[env]\nepisode_length = 30\n'
    )
    env = adversar.parallel_env(scenario=tmp_path / "s.toml", observation="local")
    assert [env.roles[a] for a in env.possible_agents] == ["cooperative", "adversary", "adversary"]
    assert env.observation == "local"
    env.reset()
    for _ in range(30):
        *_, truncations, _ = env.step(dict.fromkeys(env.agents, 0))
    assert all(truncations.values())


def test_render_modes_show_the_board(capsys):
    env = adversar.parallel_env(map="map_a", render_mode="ansi")
    env.reset()
    lines = env.render().splitlines()
    for i, (r, c) in enumerate(env.positions()):
        assert lines[r][c] == str(i + 1)
    (ar, ac) = env.targets()[0]
    assert lines[ar][ac] == "A"
    frame = adversar.parallel_env(map="map_a", render_mode="rgb_array")
    frame.reset()
    image = frame.render()
    assert image.shape == (160, 160, 3) and image.dtype == np.uint8
    r, c = frame.positions()[2]
    assert tuple(image[r * 8 + 4, c * 8 + 4]) == (220, 60, 50), "the adversary's colour"
    human = adversar.parallel_env(map="map_a", render_mode="human")
    human.reset()
    first = human._env.render_text()
    human.step(dict.fromkeys(human.agents, 0))
    assert human.render() is None
    # Printed after the reset, after the step, and once more by `render`.
    after = human._env.render_text()
    assert capsys.readouterr().out == f"t=0\n{first}\n" + 2 * f"t=1\n{after}\n"
