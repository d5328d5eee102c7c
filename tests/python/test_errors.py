"""Bad input gives a Python exception with a clear message, never a crash."""

import numpy as np
import pytest

from conftest import PAPER, load_vertiport

vertiport = load_vertiport()


@pytest.fixture
def env():
    e = vertiport.ParallelEnv(PAPER, seed=1)
    e.reset()
    return e


def test_wrong_action_shape(env):
    actions = {a: np.zeros(3) for a in env.agents}
    actions["uav_2"] = np.zeros(2)
    with pytest.raises(ValueError, match=r"uav_2.*shape \(3,\).*got shape \(2,\)"):
        env.step(actions)
    actions["uav_2"] = np.zeros((3, 1))
    with pytest.raises(ValueError, match="uav_2"):
        env.step(actions)
    actions["uav_2"] = "up"
    with pytest.raises(ValueError, match="uav_2.*3 numbers"):
        env.step(actions)
    assert env.t == 0, "nothing was stepped"


def test_nan_action(env):
    actions = {a: np.zeros(3) for a in env.agents}
    actions["uav_4"] = np.array([0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match=r"uav_4.*not finite"):
        env.step(actions)
    actions["uav_4"] = np.array([np.inf, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"uav_4.*not finite"):
        env.step(actions)
    assert env.t == 0


def test_missing_and_unknown_agents(env):
    actions = {a: np.zeros(3) for a in env.agents}
    del actions["uav_1"]
    with pytest.raises(ValueError, match="no action for active agent 'uav_1'"):
        env.step(actions)
    actions["uav_1"] = np.zeros(3)
    actions["uav_9"] = np.zeros(3)
    with pytest.raises(ValueError, match="'uav_9': not an active agent"):
        env.step(actions)


def test_actions_not_a_dict(env):
    with pytest.raises(TypeError, match="must be a dict"):
        env.step(np.zeros((6, 3)))


def test_bad_seeds_and_episode():
    with pytest.raises(ValueError, match="seed: -1"):
        vertiport.ParallelEnv(PAPER, seed=-1)
    e = vertiport.ParallelEnv(PAPER, seed=1)
    with pytest.raises(ValueError, match="seed: 1.5"):
        e.reset(seed=1.5)
    with pytest.raises(ValueError, match="episode.*-3"):
        e.reset(options={"episode": -3})
    with pytest.raises(ValueError, match="n = 0"):
        vertiport.VectorEnv(0, PAPER)


def test_step_before_reset():
    e = vertiport.ParallelEnv(PAPER, seed=1)
    with pytest.raises(RuntimeError, match="reset"):
        e.step({})


def test_vector_env_bad_actions():
    venv = vertiport.VectorEnv(3, PAPER, seed=1)
    with pytest.raises(ValueError, match=r"shape \(3, 6, 3\), got shape \(3, 6\)"):
        venv.step(np.zeros((3, 6)))
    a = np.zeros((3, 6, 3))
    a[1, 2, 0] = np.nan
    with pytest.raises(ValueError, match="env 1 uav 2 is not finite"):
        venv.step(a)
    np.testing.assert_array_equal(venv.t, 0)
    venv.actions[0, 0, 1] = np.inf
    with pytest.raises(ValueError, match="env 0 uav 0"):
        venv.step()


def test_bad_overrides_and_scenario():
    with pytest.raises(ValueError, match="override 'num_nce': unknown"):
        vertiport.ParallelEnv(PAPER, num_nce=3)
    with pytest.raises(ValueError, match=r"override 'num_nces': value -1 must be an integer"):
        vertiport.ParallelEnv(PAPER, num_nces=-1)
    with pytest.raises(ValueError, match="override 'nce_speed': value -0.5 must be >= 0"):
        vertiport.VectorEnv(2, PAPER, nce_speed=-0.5)
    with pytest.raises(ValueError, match="exceeds the 8 pads"):
        vertiport.ParallelEnv(PAPER, num_uavs=9)
    with pytest.raises(ValueError, match="not a number"):
        vertiport.ParallelEnv(PAPER, dt="fast")
    with pytest.raises(ValueError, match="no_such.yaml"):
        vertiport.ParallelEnv("no_such.yaml")


def test_unknown_controller(env):
    with pytest.raises(ValueError, match="unknown controller 'warp'"):
        vertiport.controller("warp", env)
    with pytest.raises(ValueError, match="ompl"):
        vertiport.controller("ompl:NOPE", env)


def test_signed_distance_bad_shape():
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        vertiport.signed_distance(np.zeros((4, 2)))
