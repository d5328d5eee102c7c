"""The checks of PettingZoo's parallel_api_test, written here (pettingzoo is not packaged):
dict keys, agents leaving and never coming back, stable space objects, observations inside
their spaces, truncation at the horizon."""

import numpy as np
import pytest

from conftest import PAPER, load_vertiport

vertiport = load_vertiport()


def api_check(env, num_cycles=1000, resets=2):
    env.reset(seed=0, options={"options": 1})
    steps = 0
    for _ in range(resets):
        obs, infos = env.reset()
        assert isinstance(obs, dict) and isinstance(infos, dict)
        assert set(env.agents) == set(obs) == set(infos) == set(env.possible_agents)
        for a in env.agents:
            assert env.observation_space(a).contains(obs[a]), a
        live = set(env.agents)
        finished = set()
        for _ in range(num_cycles):
            actions = {a: env.action_space(a).sample() for a in env.agents}
            obs, rew, term, trunc, info = env.step(actions)
            steps += 1
            for d in (obs, rew, term, trunc, info):
                assert isinstance(d, dict)
                assert set(d) == live, "every dict is keyed by the agents live before the step"
            for a in live:
                assert env.observation_space(a).contains(obs[a]), (a, obs[a])
                assert isinstance(rew[a], float)
                assert isinstance(term[a], bool) and isinstance(trunc[a], bool)
                assert not (term[a] and trunc[a])
                assert isinstance(info[a], dict)
            for a in env.agents:
                assert a not in finished, "agent cannot be revived once dead"
                assert env.observation_space(a) is env.observation_space(a)
                assert env.action_space(a) is env.action_space(a)
            assert set(env.agents) <= set(env.possible_agents)
            ended = {a for a in live if term[a] or trunc[a]}
            for a in ended:
                assert info[a]["outcome"] in ("success", "collision", "timeout")
            finished |= ended
            live -= ended
            assert set(env.agents) == live
            assert env.num_agents == len(live)
            if not live:
                assert finished == set(env.possible_agents)
                break
        assert not env.agents, "an episode ends within the horizon"
    return steps


def test_api_random_actions():
    env = vertiport.ParallelEnv(PAPER, seed=3)
    assert env.max_num_agents == 6
    assert env.possible_agents == [f"uav_{i}" for i in range(6)]
    assert api_check(env) > 0
    env.close()


def test_api_with_overrides_and_small_horizon():
    env = vertiport.ParallelEnv(PAPER, seed=4, num_uavs=3, num_nces=8, nce_speed=0.3, horizon_steps=25)
    assert env.possible_agents == ["uav_0", "uav_1", "uav_2"]
    api_check(env, resets=3)
    assert env.config["num_nces"] == 8 and env.config["nce_speed"] == 0.3
    assert env.config["reward_unit"] == "second" and env.config["reward_boundary_per"] == "step"
    assert env.config["start_radius"] == 0.0
    near = vertiport.ParallelEnv(PAPER, seed=4, start_radius=0.5)
    assert near.config["start_radius"] == 0.5
    near.close()


def test_truncation_at_horizon():
    env = vertiport.ParallelEnv(PAPER, seed=1, horizon_steps=20)
    env.reset()
    zero = np.zeros(3, dtype=np.float32)
    for t in range(20):
        before = list(env.agents)
        obs, rew, term, trunc, info = env.step({a: zero for a in env.agents})
        if t < 19:
            assert not any(trunc.values())
    # Hovering UAVs reach nothing: everyone still flying at step 20 is truncated, not terminated.
    assert set(trunc) == set(before)
    assert all(trunc[a] and not term[a] for a in before)
    assert all(info[a]["outcome"] == "timeout" for a in before)
    assert env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})


def test_agents_leave_when_missions_end():
    env = vertiport.ParallelEnv(PAPER, seed=1)
    ctrl = vertiport.controller("potential", env)
    env.reset()
    seen_removed = False
    while env.agents:
        before = set(env.agents)
        _, _, term, trunc, info = env.step(ctrl.act(env))
        gone = before - set(env.agents)
        assert gone == {a for a in before if term[a] or trunc[a]}
        for a in gone:
            seen_removed = True
            assert "outcome" in info[a]
    assert seen_removed


def test_layout_matches_spaces():
    env = vertiport.ParallelEnv(PAPER, seed=1)
    lay = vertiport.observation_layout(env)
    k = lay["max_entities"]
    assert k == 5 + 4 + 14
    assert lay["size"] == 9 + 16 * k == env.observation_space("uav_0").shape[0]
    assert lay["ego"] == (0, 9) and lay["entities"] == (9, 15 * k) and lay["entity_mask"] == (9 + 15 * k, k)
    assert len(lay["ego_features"]) == 9 and len(lay["entity_features"]) == 15
    obs, _ = env.reset()
    s = env.state()
    for a, o in obs.items():
        i = int(a[4:])
        ego = o[:9]
        np.testing.assert_array_equal(ego[3:6], s["uav_p"][i].astype(np.float32))
        np.testing.assert_array_equal(ego[0:3], (s["uav_destination"][i] - s["uav_p"][i]).astype(np.float32))
        rows = o[9:9 + 15 * k].reshape(k, 15)
        mask = o[9 + 15 * k:]
        n = int(mask.sum())
        assert np.all(mask[:n] == 1) and np.all(mask[n:] == 0)
        assert np.all(rows[n:] == 0)
        assert np.all(rows[:n, 0:3].sum(axis=1) == 1)
        d = lay["entity_features"].index("surface_distance")
        assert np.all(np.diff(rows[:n, d]) >= 0), "nearest first"
        assert np.all(rows[:n, d] <= env.config["sensing_range"])


def test_render_state_and_replay(tmp_path):
    path = tmp_path / "replay.jsonl"
    env = vertiport.ParallelEnv(PAPER, seed=2, render_mode="replay", replay_path=str(path), horizon_steps=5)
    env.reset()
    while env.agents:
        env.step({a: np.zeros(3) for a in env.agents})
    state = env.render()
    assert state["t"] == 5 and state["uav_p"].shape == (6, 3) and state["nce_p"].shape == (4, 3)
    env.close()
    lines = path.read_text().splitlines()
    assert len(lines) == 1 + 5 + 1  # reset, 5 steps, the render() call above
