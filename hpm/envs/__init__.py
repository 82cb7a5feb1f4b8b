"""Six environments with perturbed dynamics, each with the exact reward the planner uses.

    env = hpm.envs.make("halfcheetah", {"mass": 1.5, "damping": 1.5}, seed=0)
    r = hpm.envs.reward("halfcheetah", obs, action, next_obs)   # batched torch
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Mapping

import torch

from hpm.catalog import ENV_NAMES, check_env_name
from hpm.envs.base import ENV_CLASSES, PerturbedEnv, SettingError

for _module in pkgutil.iter_modules(__path__):  # each env class registers itself by its name
    importlib.import_module(f"{__name__}.{_module.name}")

_missing = [name for name in ENV_NAMES if name not in ENV_CLASSES]
if _missing:
    raise ImportError(f"hpm.catalog declares env(s) {', '.join(_missing)} but no module of hpm.envs defines them")
# in the catalog's order
ENVS: dict[str, type[PerturbedEnv]] = {name: ENV_CLASSES[name] for name in ENV_NAMES}


def env_class(name: str) -> type[PerturbedEnv]:
    return ENVS[check_env_name(name)]


def parameters(name: str) -> tuple[str, ...]:
    """The names of the scale factors a setting of this env must give."""
    return env_class(name).parameters


def unit_setting(name: str) -> dict[str, float]:
    """Every scale factor of the env at 1.0: its nominal dynamics."""
    return dict.fromkeys(parameters(name), 1.0)


def make(
    name: str, setting: Mapping[str, float], seed: int | None = None, episode_length: int | None = None
) -> PerturbedEnv:
    """The env `name` with its dynamics scaled by `setting`; `seed` seeds its first reset. Its
    episodes end after `episode_length` steps (the config's, per env); None: no time limit."""
    return env_class(name)(setting, seed=seed, episode_length=episode_length)


def reward(name: str, obs, action, next_obs) -> torch.Tensor:
    """The env's reward for transitions, vectorised over any leading dimensions."""
    obs, action, next_obs = (torch.as_tensor(x) for x in (obs, action, next_obs))
    return env_class(name).reward(obs, action, next_obs)


__all__ = ["ENVS", "ENV_NAMES", "PerturbedEnv", "SettingError", "env_class", "make", "parameters", "reward",
           "unit_setting"]
