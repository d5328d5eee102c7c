"""ParallelEnv (PettingZoo's parallel API) and VectorEnv (n environments stepped in C++).

Observation of one UAV (both envs): a float32 vector of D = 9 + 16 K values, K = max_entities
(default (num_uavs - 1) + num_nces + structure components: 23 for the paper scenario, D = 377):

    [0, 9)           ego: destination - p (3), p (3), v (3)            m, m/s, world frame
    [9, 9 + 15 K)    K entity rows, nearest first, zero padded:
                     is_uav, is_nce, is_structure, rel_p (3), rel_v (3), radius, axis (3),
                     half_length, surface_distance                     (SPEC section 4)
    [9 + 15 K, D)    entity mask: 1.0 for a real row, 0.0 for padding

`observation_layout(env)` gives the names and offsets. Actions: an acceleration command per
UAV, m/s^2, world frame; |a| > a_max is scaled onto the ball and costs the limit penalty.
"""

from __future__ import annotations

import json
import os

import numpy as np

from . import _vertiport
from .spaces import Box

DEFAULT_SCENARIO = os.path.join(_vertiport.source_dir, "data", "scenarios", "paper.yaml")

# Bits of VectorEnv.events.
EVENT_SUCCESS = 1
EVENT_COLLISION = 2
EVENT_BOUNDARY_EXIT = 4
# Values of VectorEnv.collision_kind.
COLLISION_KINDS = ("none", "uav", "structure", "nce")


def _load(scenario, overrides):
    return _vertiport.load_model(os.fspath(scenario), dict(overrides))


def _observation_bounds(layout, config):
    low = np.full(layout["size"], -np.inf, dtype=np.float32)
    high = np.full(layout["size"], np.inf, dtype=np.float32)
    k = layout["max_entities"]
    start = layout["entities"][0]
    f = layout["entity_features"]
    n, at = len(f), f.index
    rows_lo = low[start:start + n * k].reshape(k, n)
    rows_hi = high[start:start + n * k].reshape(k, n)
    types = [at("is_uav"), at("is_nce"), at("is_structure")]
    axis = [at("axis_x"), at("axis_y"), at("axis_z")]
    rows_lo[:, types], rows_hi[:, types] = 0.0, 1.0       # type one-hot
    rows_lo[:, at("radius")] = 0.0
    rows_lo[:, axis], rows_hi[:, axis] = -1.0, 1.0        # unit axis (zero for spheres)
    rows_lo[:, at("half_length")] = 0.0
    rows_hi[:, at("surface_distance")] = config["sensing_range"]  # only entities within range
    m0 = layout["entity_mask"][0]
    low[m0:m0 + k], high[m0:m0 + k] = 0.0, 1.0
    return low, high


def observation_layout(env) -> dict:
    """Names and offsets of the observation vector: {"size", "max_entities", "ego": (offset,
    length), "entities": (offset, length), "entity_mask": (offset, length), "ego_features",
    "entity_features"}."""
    return dict(env.layout)


def _check_seed(seed):
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2**64:
        raise ValueError(f"seed: {seed!r} must be an integer in [0, 2^64)")
    return int(seed)


def _space_seed(seed, index):
    return np.random.SeedSequence([int(seed) & (2**64 - 1), index])


class ParallelEnv:
    """PettingZoo ParallelEnv over one C++ episode.

    reset(seed=S) starts episode 0 of seed S; reset() without a seed plays the next episode of
    the current seed; options={"episode": k} picks episode k (the episodes of `vertiport run
    --seed S` are 0, 1, ...). Episode k of seed S is the same whoever flies it. Agents leave
    `agents` when their mission ends (success, collision: terminated; horizon: truncated).
    Overrides (keyword arguments) replace scenario fields: see vertiport.OVERRIDES.
    """

    metadata = {"name": "vertiport_v0", "render_modes": ["state", "replay"], "render_fps": 10,
                "is_parallelizable": True}

    def __init__(self, scenario=DEFAULT_SCENARIO, seed=None, render_mode=None, max_entities=None,
                 replay_path=None, **overrides):
        if render_mode not in (None, "state", "replay"):
            raise ValueError(f"render_mode: '{render_mode}' is not one of None, 'state', 'replay'")
        if render_mode == "replay" and not replay_path:
            raise ValueError("render_mode 'replay' needs replay_path (a JSONL file to write)")
        self.render_mode = render_mode
        self._replay_path = replay_path
        self._replay = None
        self._model = _load(scenario, overrides)
        self._env = _vertiport.Env(self._model, -1 if max_entities is None else int(max_entities))
        self.config = self._model.config
        self.layout = self._env.layout
        self.possible_agents = list(self._env.names)
        self.agents = []
        self._seed = _check_seed(self.config["seed"] if seed is None else seed)
        self._next_episode = 0
        low, high = _observation_bounds(self.layout, self.config)
        a_max = self.config["a_max"]
        self._obs_spaces = {a: Box(low, high, dtype=np.float32, seed=_space_seed(self._seed, 2 * i))
                            for i, a in enumerate(self.possible_agents)}
        self._act_spaces = {a: Box(-a_max, a_max, (3,), np.float32, seed=_space_seed(self._seed, 2 * i + 1))
                            for i, a in enumerate(self.possible_agents)}

    # --- PettingZoo API ---------------------------------------------------------------
    def observation_space(self, agent):
        return self._obs_spaces[agent]

    def action_space(self, agent):
        return self._act_spaces[agent]

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)

    @property
    def unwrapped(self):
        return self

    def reset(self, seed=None, options=None):
        if seed is not None:
            self._seed = _check_seed(seed)
            self._next_episode = 0
            for i, a in enumerate(self.possible_agents):
                self._obs_spaces[a].seed(_space_seed(self._seed, 2 * i))
                self._act_spaces[a].seed(_space_seed(self._seed, 2 * i + 1))
        episode = self._next_episode
        if options and "episode" in options:
            episode = options["episode"]
            if isinstance(episode, bool) or not isinstance(episode, (int, np.integer)) or episode < 0:
                raise ValueError(f"reset: options['episode'] = {episode!r} must be an integer >= 0")
            episode = int(episode)
        self._env.reset(self._seed, episode)
        self._next_episode = episode + 1
        self.agents = self._env.agents()
        obs = self._env.observations()
        if self.render_mode == "replay":
            self.render()
        return obs, {a: {} for a in self.agents}

    def step(self, actions):
        if not isinstance(actions, dict):
            raise TypeError(f"step: actions must be a dict {{agent: action (3,)}}, got {type(actions).__name__}")
        obs, rewards, terms, truncs, infos, self.agents = self._env.step_dicts(actions)
        if self.render_mode == "replay":
            self.render()
        return obs, rewards, terms, truncs, infos

    def render(self):
        """The full state as a dict of arrays (mode None or "state"); with "replay" also appends
        it as one JSON line to replay_path."""
        state = self._env.state()
        if self.render_mode == "replay":
            if self._replay is None:
                self._replay = open(self._replay_path, "w")
            record = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in state.items()}
            self._replay.write(json.dumps(record) + "\n")
        return state

    def close(self):
        if self._replay is not None:
            self._replay.close()
            self._replay = None

    # --- beyond PettingZoo ------------------------------------------------------------
    @property
    def seed(self):
        return self._seed

    @property
    def episode(self):
        return self._env.episode

    @property
    def t(self):
        return self._env.t

    def state(self):
        """Same as render() without writing anything."""
        return self._env.state()


class VectorEnv:
    """n environments stepped together in C++, with auto-reset, into preallocated arrays.

    Environment e plays episodes e, e + n, e + 2n, ... of the seed (as core::VectorEnv does).
    Every array below is allocated once and overwritten in place by step(); step() returns the
    same tuple (observations, rewards, terminated, truncated, done) every call.

        actions        (n, U, 3) float64  input; write into it and call step(), or pass one
        observations   (n, U, D) float32  padded layout (module docstring); zero if inactive
        ego            (n, U, 9)          view of observations
        entities       (n, U, K, 15)      view of observations
        entity_mask    (n, U, K)          view of observations: 1.0 = real entity row
        agent_mask     (n, U)     bool    UAV active now (its observation is valid)
        rewards        (n, U)     float64 reward of the last step (0 for UAVs inactive in it)
        terminated     (n, U)     bool    mission ended in the last step (success, collision)
        truncated      (n, U)     bool    still flying at the horizon in the last step
        events         (n, U)     uint8   EVENT_SUCCESS | EVENT_COLLISION | EVENT_BOUNDARY_EXIT
        collision_kind (n, U)     int8    index into COLLISION_KINDS for a collision
        done           (n,)       bool    the episode ended in the last step and was reset
        episode, t     (n,)               episode index and step count now

    After a done, observations and agent_mask already belong to the next episode, while
    rewards, terminated, truncated and events belong to the step that finished the old one.
    A non-finite action of an active UAV or a wrong shape raises ValueError before anything
    is stepped.
    """

    def __init__(self, n, scenario=DEFAULT_SCENARIO, seed=None, max_entities=None, **overrides):
        self._model = _load(scenario, overrides)
        self.config = self._model.config
        self._seed = _check_seed(self.config["seed"] if seed is None else seed)
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"VectorEnv: n = {n!r} must be an integer >= 1")
        self.num_envs = int(n)
        self._core = _vertiport.VectorEnvCore(self._model, self.num_envs, self._seed,
                                              -1 if max_entities is None else int(max_entities))
        self.layout = self._core.layout
        self.num_uavs = self.config["num_uavs"]
        c = self._core
        self.actions, self.observations, self.agent_mask = c.actions, c.observations, c.agent_mask
        self.rewards, self.terminated, self.truncated = c.rewards, c.terminated, c.truncated
        self.events, self.collision_kind, self.done = c.events, c.collision_kind, c.done
        self.episode, self.t = c.episode, c.t
        k = self.layout["max_entities"]
        e0, m0 = self.layout["entities"][0], self.layout["entity_mask"][0]
        self.ego = self.observations[..., :9]
        self.entities = self.observations[..., e0:e0 + 15 * k].reshape(self.num_envs, self.num_uavs, k, 15)
        self.entity_mask = self.observations[..., m0:m0 + k]
        assert np.shares_memory(self.entities, self.observations)
        low, high = _observation_bounds(self.layout, self.config)
        self.single_observation_space = Box(low, high, dtype=np.float32)
        a = self.config["a_max"]
        self.single_action_space = Box(-a, a, (3,), np.float32, seed=_space_seed(self._seed, 1))

    def reset(self, seed=None):
        """Restarts every environment (episodes 0..n-1 of `seed`, default: the current one)."""
        if seed is not None:
            self._seed = _check_seed(seed)
            self.single_action_space.seed(_space_seed(self._seed, 1))
        self._core.reset(self._seed)
        return self.observations, self.agent_mask

    def step(self, actions=None):
        return self._core.step(actions)

    @property
    def agent_steps(self):
        """UAV steps simulated so far (active UAVs only)."""
        return self._core.agent_steps

    @property
    def episodes_done(self):
        return self._core.episodes_done

    def close(self):
        pass
