"""Python front of the vertiport testbed: a PettingZoo-style ParallelEnv, a batched VectorEnv
stepped in C++, the project's controllers and safety layer, and the geometry kernel.

    import vertiport
    env = vertiport.ParallelEnv(seed=1, num_nces=6)
    obs, infos = env.reset()
    obs, rew, term, trunc, infos = env.step({a: env.action_space(a).sample() for a in env.agents})
"""

from . import _vertiport
from .envs import ParallelEnv, VectorEnv, observation_layout
from .controllers import controller, SafetyFilter
from .evaluate import evaluate, RunAccumulator
from .geometry import signed_distance
from .spaces import Box

__all__ = ["ParallelEnv", "VectorEnv", "observation_layout", "controller", "SafetyFilter",
           "evaluate", "RunAccumulator", "signed_distance", "Box", "OVERRIDES", "DEFAULT_SCENARIO"]

OVERRIDES = tuple(_vertiport.override_names)
from .envs import DEFAULT_SCENARIO  # noqa: E402
