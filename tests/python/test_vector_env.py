"""VectorEnv: auto-reset, preallocated outputs, agreement with ParallelEnv."""

import numpy as np

from conftest import PAPER, load_vertiport

vertiport = load_vertiport()


def test_auto_reset_at_horizon():
    n, horizon = 3, 15
    venv = vertiport.VectorEnv(n, PAPER, seed=5, horizon_steps=horizon)
    obs, mask = venv.reset()
    assert obs.shape == (n, 6, venv.layout["size"]) and mask.all()
    np.testing.assert_array_equal(venv.episode, np.arange(n))
    buffers = [venv.observations, venv.rewards, venv.done]
    for t in range(horizon):
        out = venv.step(np.zeros((n, 6, 3)))
        assert out[0] is venv.observations and out[4] is venv.done
        if t < horizon - 1:
            assert not venv.done.any()
    # Hovering: every env hits the horizon at once, truncates every UAV and starts episode e + n.
    assert venv.done.all()
    assert venv.truncated.all() and not venv.terminated.any()
    np.testing.assert_array_equal(venv.episode, np.arange(n) + n)
    np.testing.assert_array_equal(venv.t, 0)
    assert venv.agent_mask.all()
    assert venv.episodes_done == n
    assert [venv.observations, venv.rewards, venv.done] == buffers  # same objects
    # The new observations are those of ParallelEnv's episode e + n.
    env = vertiport.ParallelEnv(PAPER, seed=5, horizon_steps=horizon)
    for e in range(n):
        o, _ = env.reset(seed=5, options={"episode": e + n})
        for i in range(6):
            np.testing.assert_array_equal(venv.observations[e, i], o[f"uav_{i}"])


def test_matches_parallel_env_with_same_actions():
    n = 4
    # A short horizon so that every env ends and resets a few times in 300 steps.
    venv = vertiport.VectorEnv(n, PAPER, seed=9, horizon_steps=70)
    envs = [vertiport.ParallelEnv(PAPER, seed=9, horizon_steps=70) for _ in range(n)]
    for e, env in enumerate(envs):
        env.reset(seed=9, options={"episode": e})
    rng = np.random.default_rng(0)
    finished = 0
    for _ in range(300):
        a = rng.uniform(-1, 1, size=(n, 6, 3))
        venv.step(a)
        for e, env in enumerate(envs):
            live = list(env.agents)
            obs, rew, term, trunc, _ = env.step({ag: a[e, int(ag[4:])] for ag in live})
            for ag in live:
                i = int(ag[4:])
                assert venv.rewards[e, i] == rew[ag]
                assert venv.terminated[e, i] == term[ag] and venv.truncated[e, i] == trunc[ag]
            assert venv.done[e] == (not env.agents)
            if not env.agents:
                finished += 1
                env.reset(options={"episode": env.episode + n})
            for i in range(6):
                ag = f"uav_{i}"
                assert venv.agent_mask[e, i] == (ag in env.agents)
                if ag in env.agents:
                    np.testing.assert_array_equal(venv.observations[e, i], env._env.observe(i))
                else:
                    assert not venv.observations[e, i].any()
    assert finished >= 4 * n
    assert venv.episodes_done == finished


def test_views_share_memory_and_events():
    venv = vertiport.VectorEnv(2, PAPER, seed=1)
    k = venv.layout["max_entities"]
    assert venv.entities.shape == (2, 6, k, 15) and venv.entity_mask.shape == (2, 6, k)
    assert np.shares_memory(venv.entities, venv.observations)
    assert np.shares_memory(venv.ego, venv.observations)
    # Fly straight down hard: UAVs leave the airspace or hit something; events are flagged.
    seen = 0
    for _ in range(100):
        venv.actions[:] = 0.0
        venv.actions[..., 2] = -1.0
        venv.step()
        seen |= int(np.bitwise_or.reduce(venv.events, axis=None))
        assert np.all(venv.terminated == ((venv.events & (vertiport.envs.EVENT_SUCCESS | vertiport.envs.EVENT_COLLISION)) != 0))
        col = (venv.events & vertiport.envs.EVENT_COLLISION) != 0
        assert np.all((venv.collision_kind != 0) == col)
    assert seen & vertiport.envs.EVENT_COLLISION
