"""Six environments with perturbed dynamics, each with the exact reward the planner uses.

    env = hpm.envs.make("halfcheetah", {"mass": 1.5, "damping": 1.5}, seed=0)
    r = hpm.envs.reward("halfcheetah", obs, action, next_obs)   # batched torch
"""

from __future__ import annotations

from typing import Mapping

import torch

from hpm.catalog import ENV_NAMES
from hpm.envs.base import PerturbedEnv, SettingError
from hpm.envs.locomotion import AntEnv, HalfCheetahEnv, HopperEnv, SlimHumanoidEnv, SwimmerEnv
from hpm.envs.pendulum import PendulumEnv

ENVS: dict[str, type[PerturbedEnv]] = {
    cls.name: cls
    for cls in (PendulumEnv, HalfCheetahEnv, SwimmerEnv, AntEnv, SlimHumanoidEnv, HopperEnv)
}


def env_class(name: str) -> type[PerturbedEnv]:
    try:
        return ENVS[name]
    except KeyError:
        raise KeyError(f"unknown env {name!r}; known envs: {', '.join(ENV_NAMES)}") from None


def parameters(name: str) -> tuple[str, ...]:
    """The names of the scale factors a setting of this env must give."""
    return env_class(name).parameters


def make(
    name: str, setting: Mapping[str, float], seed: int | None = None, episode_length: int | None = None
) -> PerturbedEnv:
    """The env `name` with its dynamics scaled by `setting`; `seed` seeds its first reset."""
    return env_class(name)(setting, seed=seed, episode_length=episode_length)


def reward(name: str, obs, action, next_obs) -> torch.Tensor:
    """The env's reward for transitions, vectorised over any leading dimensions."""
    obs, action, next_obs = (torch.as_tensor(x) for x in (obs, action, next_obs))
    return env_class(name).reward(obs, action, next_obs)


__all__ = ["ENVS", "ENV_NAMES", "PerturbedEnv", "SettingError", "env_class", "make", "parameters", "reward"]
