"""Controllers from Python, the Python evaluation loop against `vertiport run`, the safety
filter and the vectorised geometry kernel."""

import json
import os
import subprocess

import numpy as np
import pytest

from conftest import BINARY, PAPER, ROOT, load_vertiport

vertiport = load_vertiport()

# Keys of summary.json that measure time, not outcomes.
TIMING = {"wall_time_s", "env_steps_per_s", "sim_only_env_steps_per_s", "controller_time_s"}


def outcome_keys(summary):
    return {k: v for k, v in summary.items() if k not in TIMING and k not in
            ("controller", "safety", "scenario", "scenario_file", "seed", "episodes", "controller_stats",
             "safety_stats", "safety_params", "information", "scenario_params", "sensing_range_m",
             "schema_version")}  # the file's version, not a metric


@pytest.mark.skipif(not os.path.exists(BINARY), reason=f"vertiport binary not built at {BINARY}")
@pytest.mark.parametrize("name", ["potential", "straight"])
def test_python_evaluation_equals_vertiport_run(tmp_path, name):
    episodes, seed = 8, 1
    subprocess.run([BINARY, "run", "--scenario", PAPER, "--controller", name, "--episodes", str(episodes),
                    "--seed", str(seed), "--out", str(tmp_path)], check=True, capture_output=True)
    with open(tmp_path / "summary.json") as f:
        cpp = json.load(f)
    py = vertiport.evaluate(name, PAPER, episodes=episodes, seed=seed)
    assert py["controller"] == name and py["uav_missions"] == 6 * episodes
    assert outcome_keys(py) == outcome_keys(cpp)


@pytest.mark.skipif(not os.path.exists(BINARY), reason=f"vertiport binary not built at {BINARY}")
def test_python_and_the_binary_know_the_same_controllers(tmp_path):
    # One registry (controllers/controllers.h): an unknown name lists the same families in both.
    run = subprocess.run([BINARY, "run", "--scenario", PAPER, "--controller", "warp", "--episodes", "1",
                          "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 2
    cpp = run.stderr.strip().removeprefix("error: ")
    env = vertiport.ParallelEnv(PAPER, seed=1)
    with pytest.raises(ValueError) as e:
        vertiport.controller("warp", env)
    assert str(e.value) == cpp and "potential" in cpp
    assert ("dream:<policy file>" in cpp) == vertiport._vertiport.with_learning


def test_python_policy_through_evaluate():
    def hover(env, obs):
        return {a: np.zeros(3) for a in env.agents}

    s = vertiport.evaluate(hover, PAPER, episodes=2, seed=1, horizon_steps=10)
    assert s["timeout_rate"] == 1.0 and s["uav_missions"] == 12 and s["env_steps"] == 20


def test_controller_act_shapes_and_episode_start():
    env = vertiport.ParallelEnv(PAPER, seed=1)
    ctrl = vertiport.controller("potential", env)
    env.reset()
    a = ctrl.act(env)
    assert set(a) == set(env.agents) and all(np.shape(v) == (3,) for v in a.values())
    assert ctrl.act_array(env).shape == (6, 3)
    other = vertiport.ParallelEnv(PAPER, seed=1)
    other.reset()
    with pytest.raises(ValueError, match="another environment"):
        ctrl.act(other)


@pytest.mark.skipif(not vertiport._vertiport.with_learning, reason="built without learning/")
def test_learned_controller():
    env = vertiport.ParallelEnv(PAPER, seed=1)
    ctrl = vertiport.controller("dream:" + os.path.join(ROOT, "data", "policies", "dream.pt"), env)
    env.reset()
    a = ctrl.act_array(env)
    assert a.shape == (6, 3) and np.all(np.isfinite(a)) and np.any(a != 0)


@pytest.mark.skipif(not os.path.exists(BINARY), reason=f"vertiport binary not built at {BINARY}")
@pytest.mark.skipif(not vertiport._vertiport.with_learning, reason="built without learning/")
def test_run_states_the_sensing_range_each_controller_used(tmp_path):
    # The scenario's sensing_range binds controllers without a range of their own; a learned
    # policy keeps the range it was trained with (1.5 m for the shipped ones), and so does the
    # safety layer around it. summary.json says which range each one used.
    scenario = tmp_path / "narrow.yaml"
    scenario.write_text(f"vertiport: {ROOT}/data/vertiport.yaml\nhorizon_steps: 5\nsensing_range: 2.5\n")

    def run(controller, *extra):
        out = tmp_path / str(len(list(tmp_path.iterdir())))
        subprocess.run([BINARY, "run", "--scenario", str(scenario), "--controller", controller,
                        "--episodes", "1", "--seed", "1", "--out", str(out), *extra],
                       check=True, capture_output=True, cwd=ROOT)
        with open(out / "summary.json") as f:
            return json.load(f)

    policy = "dream:" + os.path.join(ROOT, "data", "policies", "dream.pt")
    learned = run(policy, "--safety", "ipopt")
    assert learned["sensing_range_m"] == {"scenario": 2.5, "controller": 1.5, "safety_layer": 1.5}
    assert learned["scenario_params"]["sensing_range"] == 2.5
    assert run("potential")["sensing_range_m"] == {"scenario": 2.5, "controller": 2.5}
    wide = run(policy, "--safety", "ipopt,sensing_range=inf")
    assert wide["sensing_range_m"] == {"scenario": 2.5, "controller": 1.5, "safety_layer": "inf"}


def test_safety_filter_changes_only_unsafe_actions():
    env = vertiport.ParallelEnv(PAPER, seed=1)
    env.reset()
    guard = vertiport.SafetyFilter(env)
    # Hovering at t = 0 is safe: the filter must leave it alone.
    zero = {a: np.zeros(3) for a in env.agents}
    out = guard.filter(env, zero)
    assert not guard.last_modified.any()
    assert all(np.array_equal(out[a], zero[a]) for a in zero)
    # Drive every UAV at full acceleration towards the nearest structure component for a
    # while: at some step the filter must step in.
    modified = 0
    for _ in range(40):
        if not env.agents:
            break
        s = env.state()
        proposed = {}
        for ag in env.agents:
            i = int(ag[4:])
            o = env._env.observe(i)
            rel = o[9 + 3:9 + 6]  # nearest entity's centre, relative
            proposed[ag] = rel / max(np.linalg.norm(rel), 1e-9)
        safe = guard.filter(env, proposed)
        modified += int(guard.last_modified.sum())
        for ag in proposed:
            assert np.linalg.norm(safe[ag]) <= env.config["a_max"] * (1 + 1e-6) or not guard.last_modified[int(ag[4:])]
        env.step(safe)
    assert modified > 0
    assert guard.stats()["uav_steps"] > 0


@pytest.mark.skipif(not os.path.exists(BINARY), reason=f"vertiport binary not built at {BINARY}")
def test_signed_distance_matches_geometry_distances():
    pts = np.array([[1, 0, 2], [1, 0, 0.9], [0, 0, 3], [0.5, 0, 1.4], [2, 2, 0.5]], dtype=float)
    out = subprocess.run([BINARY, "geometry-distances"], input="\n".join(" ".join(map(str, p)) for p in pts),
                         capture_output=True, text=True, check=True).stdout.split("\n")
    d, comp = vertiport.signed_distance(pts)
    assert d.shape == (5,) and comp.shape == (5,)
    for line, di in zip(out, d):
        expected = float(line.split()[0])
        assert di == expected  # both print or hold the same double (%.17g)
    grid = np.random.default_rng(0).uniform(-3, 3, size=(4, 5, 3))
    dg, cg = vertiport.signed_distance(grid)
    assert dg.shape == (4, 5) and cg.shape == (4, 5)
    flat, _ = vertiport.signed_distance(grid.reshape(-1, 3))
    np.testing.assert_array_equal(dg.reshape(-1), flat)
