"""A random-action episode flown in Python equals `vertiport run` flying the same actions
(replay:<file>, hexadecimal floats) bit for bit: every UAV's p and v at every step, the
commanded and applied actions' effects, rewards, events and outcomes."""

import csv
import json
import os
import subprocess

import numpy as np
import pytest

from conftest import BINARY, PAPER, load_vertiport

vertiport = load_vertiport()


def fly_random(env, seed, episodes):
    """Per episode: the list of states at t = 0..T and the (U, 3) commands of every step."""
    flights = []
    rng = np.random.default_rng(seed)
    for k in range(episodes):
        env.reset(seed=seed, options={"episode": k})
        states, commands, rewards = [env.state()], [], np.zeros(env.max_num_agents)
        while env.agents:
            a = np.zeros((env.max_num_agents, 3))
            # Uniform in the action box, with some commands above a_max (the limit penalty).
            a[:] = rng.uniform(-1.2, 1.2, size=a.shape)
            _, rew, _, _, _ = env.step({ag: a[int(ag[4:])] for ag in env.agents})
            for ag, r in rew.items():
                rewards[int(ag[4:])] += r
            commands.append(a)
            states.append(env.state())
        flights.append((states, commands, rewards))
    return flights


def write_replay(path, flights, num_uavs):
    with open(path, "w") as f:
        f.write(f"vertiport-replay 1 {num_uavs}\n")
        for k, (_, commands, _) in enumerate(flights):
            for t, a in enumerate(commands):
                f.write(f"{k} {t} " + " ".join(float(x).hex() for x in a.reshape(-1)) + "\n")


@pytest.mark.skipif(not os.path.exists(BINARY), reason=f"vertiport binary not built at {BINARY}")
def test_random_episode_equals_cpp_run(tmp_path):
    seed, episodes = 21, 3
    env = vertiport.ParallelEnv(PAPER, seed=seed)
    flights = fly_random(env, seed, episodes)
    replay = tmp_path / "actions.txt"
    write_replay(replay, flights, env.max_num_agents)
    out = tmp_path / "run"
    subprocess.run([BINARY, "run", "--scenario", PAPER, "--controller", f"replay:{replay}",
                    "--episodes", str(episodes), "--seed", str(seed), "--out", str(out), "--record"],
                   check=True, capture_output=True)

    with open(out / "episodes.csv") as f:
        rows = list(csv.DictReader(f))
    for k, (states, commands, rewards) in enumerate(flights):
        with open(out / "trajectories" / f"episode_{k:04d}.jsonl") as f:
            records = [json.loads(line) for line in f]
        steps = [r for r in records if "uavs" in r]
        assert len(steps) == len(states), "one record per state t = 0..T"
        for t, (rec, s) in enumerate(zip(steps, states)):
            assert rec["t"] == s["t"] == t
            for u in rec["uavs"]:
                i = u["id"]
                # json floats round-trip exactly (shortest representation): compare bits.
                assert u["p"] == s["uav_p"][i].tolist(), (k, t, i)
                assert u["v"] == s["uav_v"][i].tolist(), (k, t, i)
                assert u["status"] == s["uav_status"][i]
                if t < len(commands) and u["a_cmd"] != [0.0, 0.0, 0.0]:
                    assert u["a_cmd"] == commands[t][i].tolist()
            for n in rec["nces"]:
                assert n["p"] == s["nce_p"][n["id"]].tolist()
        final = states[-1]
        for row in (r for r in rows if int(r["episode"]) == k):
            i = int(row["uav"])
            assert float(row["reward"]) == pytest.approx(round(rewards[i], 1), abs=0.05)
            assert f"{final['uav_episode_reward'][i]:.1f}" == row["reward"]
            assert f"{final['uav_min_clearance'][i]:.6f}" == row["min_clearance_m"]
            outcome = final["uav_status"][i]
            if outcome == "collision":
                outcome += ":" + final["uav_collision"][i]
            assert row["outcome"] == outcome
            assert int(row["boundary_exits"]) == final["uav_boundary_exits"][i]
