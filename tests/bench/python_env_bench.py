"""Throughput of the Python module with random actions (medians of repetitions).

    PYTHONPATH=build/python /usr/bin/python3 tests/bench/python_env_bench.py [--repetitions 5]

Wall-clock rates are the figures; the CPU-time rates (process_time) tell how much of the
gap is other jobs on a shared machine. VectorEnv(n): agent steps/s (active UAVs stepped) with actions drawn in place into the
preallocated action buffer every step. ParallelEnv: env steps/s of reset/step with a dict of
per-agent actions built every step from a pregenerated pool (the dict building is counted).
"""

import argparse
import os
import statistics
import sys
import time

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))
import vertiport  # noqa: E402

PAPER = os.path.join(ROOT, "data", "scenarios", "paper.yaml")


def bench_vector(n, steps, rng):
    venv = vertiport.VectorEnv(n, PAPER, seed=1)
    buf = venv.actions
    for _ in range(20):  # warm-up
        rng.random(out=buf)
        venv.step()
    start_agents = venv.agent_steps
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        rng.random(out=buf)   # uniform [0, 1) in place, then to [-1, 1)
        buf *= 2.0
        buf -= 1.0
        venv.step()
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    agents = venv.agent_steps - start_agents
    return agents / dt, steps * n / dt, agents / cpu


def bench_parallel(steps, rng):
    env = vertiport.ParallelEnv(PAPER, seed=1)
    pool = rng.uniform(-1, 1, size=(1024, 6, 3)).astype(np.float32)
    rows = {a: i for i, a in enumerate(env.possible_agents)}
    env.reset()
    t0, c0 = time.perf_counter(), time.process_time()
    for t in range(steps):
        if not env.agents:
            env.reset()
        p = pool[t & 1023]
        env.step({a: p[rows[a]] for a in env.agents})
    return steps / (time.perf_counter() - t0), steps / (time.process_time() - c0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repetitions", type=int, default=5)
    ap.add_argument("--vector-steps", type=int, default=2000)
    ap.add_argument("--parallel-steps", type=int, default=50000)
    ap.add_argument("--n", type=int, default=64)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    vec = [bench_vector(args.n, args.vector_steps, rng) for _ in range(args.repetitions)]
    par = [bench_parallel(args.parallel_steps, rng) for _ in range(args.repetitions)]
    agents = statistics.median(v[0] for v in vec)
    envs = statistics.median(v[1] for v in vec)
    agents_cpu = statistics.median(v[2] for v in vec)
    print(f"VectorEnv({args.n}), random actions: median {agents:,.0f} agent steps/s wall clock "
          f"({envs:,.0f} env steps/s; {agents_cpu:,.0f} agent steps per CPU second) over "
          f"{args.repetitions} x {args.vector_steps} steps; all (wall): {', '.join(f'{v[0]:,.0f}' for v in vec)}")
    print(f"ParallelEnv, random actions: median {statistics.median(p[0] for p in par):,.0f} env steps/s wall clock "
          f"({statistics.median(p[1] for p in par):,.0f} per CPU second) over {args.repetitions} x "
          f"{args.parallel_steps} steps; all (wall): {', '.join(f'{p[0]:,.0f}' for p in par)}")
    print(f"load average while measuring: {os.getloadavg()[0]:.1f} (2 cores)")


if __name__ == "__main__":
    main()
