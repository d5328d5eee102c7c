"""The evaluation loop of `vertiport run` in Python: the same episodes (episode k of seed S),
the same metrics (the C++ summary code), for a C++ controller or a Python policy."""

from __future__ import annotations

import json
import time

from . import _vertiport
from .controllers import Controller
from .envs import DEFAULT_SCENARIO, ParallelEnv


class RunAccumulator:
    """Collects finished episodes of a ParallelEnv; summary() is summary.json's metrics."""

    def __init__(self):
        self._core = _vertiport.RunAccumulator()

    def add_episode(self, env, limit_exceeded_steps=0):
        self._core.add_episode(env._env)
        self._core.add_limit_steps(int(limit_exceeded_steps))

    def summary(self, wall_time_s=0.0):
        self._core.set_wall_time(float(wall_time_s))
        return json.loads(self._core.summary_json())

    def missions(self):
        return self._core.missions()


def evaluate(policy, scenario=DEFAULT_SCENARIO, episodes=100, seed=1, safety="none", env=None,
             **overrides):
    """Flies episodes 0..episodes-1 of `seed` and returns the summary (the keys of
    summary.json). `policy`: a controller name (as `vertiport run --controller`) or a callable
    policy(env, observations) -> {agent: action}, called with the observations of the agents
    still flying (env.agents). With a safety spec (as `run --safety`) a name gets the C++
    safety layer, a callable's actions go through SafetyFilter."""
    from .controllers import SafetyFilter

    env = env or ParallelEnv(scenario, seed=seed, **overrides)
    c = env.config
    ideal_link = c["link_latency_ms"] == 0 and c["link_jitter_ms"] == 0 and c["link_loss"] == 0
    if isinstance(policy, str):
        ctrl = Controller(policy, env, safety=safety)
        act = lambda e, obs: ctrl.act(e)  # noqa: E731
        name = ctrl.name
        placement = ctrl.placement
    else:
        placement = "onboard" if safety == "none" else "edge"  # the layer runs at the edge
        guard = SafetyFilter(env, safety) if safety != "none" else None
        act = (lambda e, obs: guard.filter(e, policy(e, obs))) if guard else policy  # noqa: E731
        name = getattr(policy, "__name__", "python")
    if placement == "edge" and not ideal_link:
        # Commands of an edge controller cross the link in `vertiport run` only; flying them
        # here undelayed would not be the same run.
        raise ValueError(f"evaluate: {name}: an edge controller over a non-ideal link "
                         "(scenario link) is evaluated by `vertiport run`, not here")
    acc = RunAccumulator()
    start = time.perf_counter()
    for k in range(episodes):
        obs, _ = env.reset(seed=seed, options={"episode": k})
        limit_steps = 0
        while env.agents:
            obs, _, _, _, infos = env.step(act(env, {a: obs[a] for a in env.agents}))
            limit_steps += sum(1 for i in infos.values() if i.get("limit_exceeded"))
        acc.add_episode(env, limit_steps)
    summary = acc.summary(time.perf_counter() - start)
    summary.update({"controller": name, "safety": safety, "scenario": env.config["name"],
                    "seed": seed, "episodes": episodes,
                    "link": {"latency_ms": c["link_latency_ms"], "jitter_ms": c["link_jitter_ms"],
                             "loss": c["link_loss"], "placement": placement}})
    return summary
