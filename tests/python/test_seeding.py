"""Same seed, same trajectories; reset(seed) reproducible; episode k of seed S is fixed."""

import numpy as np

from conftest import PAPER, load_vertiport

vertiport = load_vertiport()


def rollout(env, seed=None, options=None, steps=60):
    obs, _ = env.reset(seed=seed, options=options)
    trace = [sorted((a, o.tobytes()) for a, o in obs.items())]
    for _ in range(steps):
        if not env.agents:
            break
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rew, term, trunc, _ = env.step(actions)
        trace.append(sorted((a, o.tobytes(), rew[a], term[a], trunc[a], actions[a].tobytes()) for a, o in obs.items()))
    return trace, env.state()


def test_same_seed_same_trajectory():
    a = vertiport.ParallelEnv(PAPER, seed=11)
    b = vertiport.ParallelEnv(PAPER, seed=11)
    ta, sa = rollout(a, seed=11)
    tb, sb = rollout(b, seed=11)
    assert ta == tb
    np.testing.assert_array_equal(sa["uav_p"], sb["uav_p"])
    tc, _ = rollout(b, seed=12)
    assert tc != ta


def test_reset_seed_reproducible_after_other_episodes():
    env = vertiport.ParallelEnv(PAPER, seed=5)
    first, _ = rollout(env, seed=5)
    rollout(env)            # next episode
    rollout(env, seed=99)   # another seed
    again, _ = rollout(env, seed=5)
    assert again == first


def test_episode_option_and_sequence():
    env = vertiport.ParallelEnv(PAPER, seed=7)
    env.reset(seed=7)
    env.reset()
    s1 = env.state()
    assert s1["episode"] == 1
    env.reset(seed=7, options={"episode": 1})
    s2 = env.state()
    np.testing.assert_array_equal(s1["uav_start"], s2["uav_start"])
    np.testing.assert_array_equal(s1["nce_p"], s2["nce_p"])
    env.reset(options={"episode": 2})
    assert not np.array_equal(env.state()["uav_start"], s1["uav_start"]) or \
        not np.array_equal(env.state()["nce_p"], s1["nce_p"])


def test_nce_paths_do_not_depend_on_actions():
    env = vertiport.ParallelEnv(PAPER, seed=3)

    def nce_path(policy):
        env.reset(seed=3, options={"episode": 4})
        path = [env.state()["nce_p"]]
        while env.agents and len(path) < 40:
            env.step({a: policy(a) for a in env.agents})
            path.append(env.state()["nce_p"])
        return path

    random_path = nce_path(lambda a: env.action_space(a).sample())
    hover_path = nce_path(lambda a: np.zeros(3))
    n = min(len(random_path), len(hover_path))
    assert n > 1
    for x, y in zip(random_path[:n], hover_path[:n]):
        np.testing.assert_array_equal(x, y)
