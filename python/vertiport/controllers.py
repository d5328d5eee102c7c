"""The project's controllers and the safety layer, callable from Python."""

from __future__ import annotations

import json

import numpy as np

from . import _vertiport


def _core_env(env):
    return getattr(env, "_env", env)


class Controller:
    """A C++ controller flying one ParallelEnv. It reads the full state (classical controllers)
    or builds its own observation (learned ones); BeginEpisode runs on the first act() of each
    episode."""

    def __init__(self, name, env, safety="none"):
        self._core = _vertiport.Controller(name, _core_env(env), safety)
        self.name = self._core.name
        # "onboard" or "edge" (core/link.h). The env's observations and the controller's view
        # follow the scenario's edge link; an edge controller's commands are returned as sent
        # (only `vertiport run` delivers them through the link).
        self.placement = self._core.placement

    def act_array(self, env):
        """(num_uavs, 3) float64 commands, m/s^2; rows of inactive UAVs are zero."""
        return self._core.act(_core_env(env))

    def act(self, env):
        """{agent: command} for the agents of `env` that are active."""
        a = self._core.act(_core_env(env))
        return {agent: a[int(agent[4:])] for agent in env.agents}

    def stats(self):
        return json.loads(self._core.stats_json())


def controller(name, env, safety="none"):
    """`vertiport.controller("potential" | "straight" | "ompl:SST" | "dream:PATH" | "nno:PATH",
    env)`: the controller of `vertiport run --controller NAME` for env's scenario; `safety` is a
    spec of `run --safety` ("ipopt", "ipopt,braking_decel=0.5", "cbf,gamma=0.2", a YAML file)
    and wraps it in the safety layer."""
    return Controller(name, env, safety)


class SafetyFilter:
    """The safety projection layer (SPEC section 5) over actions a Python policy proposes:
    filter(env, actions) returns actions of the same form (dict or (num_uavs, 3) array), each
    active UAV's command projected onto the safe set; `last_modified` tells which changed."""

    def __init__(self, env, safety="ipopt,braking_decel=0.5"):
        """`safety`: a spec of `vertiport run --safety` (not "none"); the layer senses the
        scenario's sensing_range unless the spec sets sensing_range."""
        self._core = _vertiport.SafetyFilter(_core_env(env), safety)
        self._num_uavs = _core_env(env).model.config["num_uavs"]
        self.last_modified = np.zeros(self._num_uavs, dtype=bool)

    def filter(self, env, actions):
        core_env = _core_env(env)
        if isinstance(actions, dict):
            proposed = np.zeros((self._num_uavs, 3))
            for agent, a in actions.items():
                proposed[int(agent[4:])] = a
            safe, self.last_modified = self._core.filter(core_env, proposed)
            return {agent: safe[int(agent[4:])] for agent in actions}
        safe, self.last_modified = self._core.filter(core_env, actions)
        return safe

    def stats(self):
        return json.loads(self._core.stats_json())
