"""The perturbed-dynamics environment: one gymnasium env in one fixed setting.

Every environment here wraps an unwrapped gymnasium env, so that:
- actions are normalised to [-1, 1] (clipped, then mapped onto the control range);
- episodes never terminate early and end after ``episode_length`` steps (the config's
  `episode_length`; without one an env runs until reset, as the planner's simulators do);
- the setting's factors scale the *original* model parameters, so they never compound;
- observations make the reward an exact function of (obs, action, next_obs), which
  each subclass states as ``reward`` in torch (the planner's known reward).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import gymnasium
import numpy as np
import torch
from gymnasium import spaces

from hpm import catalog


class SettingError(ValueError):
    """A setting that names unknown parameters, misses one, or has a factor that is not > 0."""


# name -> class: every PerturbedEnv subclass that declares a `name` registers itself here when its
# module is imported (hpm.envs imports every module of the package).
ENV_CLASSES: dict[str, type[PerturbedEnv]] = {}


class PerturbedEnv(gymnasium.Env):
    name: ClassVar[str]
    parameters: ClassVar[tuple[str, ...]]  # bound from hpm.catalog by `name`
    extra_observation_dims: ClassVar[int] = 0  # entries _observe adds to the base observation
    # True where the base env clips its input to the control range itself: clipping the
    # normalised action first would change nothing, so the hot path skips it.
    base_clips_actions: ClassVar[bool] = False
    metadata = {"render_modes": []}

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "name" in cls.__dict__:
            if "parameters" in cls.__dict__:
                raise TypeError(f"{cls.__name__}: parameters come from hpm.catalog, not the class body")
            cls.parameters = catalog.env_parameters(cls.name)
            if cls.name in ENV_CLASSES:
                raise TypeError(f"{cls.__name__}: env {cls.name!r} is already {ENV_CLASSES[cls.name].__name__}'s")
            ENV_CLASSES[cls.name] = cls

    def __init__(
        self,
        setting: Mapping[str, float],
        seed: int | None = None,
        episode_length: int | None = None,
    ):
        self.setting = self.check_setting(setting)
        self.episode_length = None if episode_length is None else int(episode_length)
        if self.episode_length is not None and self.episode_length <= 0:
            raise ValueError(f"episode_length must be > 0, got {episode_length}")
        self.base = self._make_base()
        self._original = self._read_parameters()
        self._write_parameters(self.setting)
        low, high = self._control_range()
        center = (high + low) / 2.0
        self._action_center = center if np.any(center) else None  # skipped when symmetric
        self._action_scale = (high - low) / 2.0
        self.action_space = spaces.Box(-1.0, 1.0, shape=low.shape, dtype=np.float32)
        obs_dim = self.base.observation_space.shape[0] + self.extra_observation_dims
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(obs_dim,), dtype=np.float64)
        self._seed = seed
        self._steps = 0

    # ----------------------------------------------------------------- settings
    @classmethod
    def check_setting(cls, setting: Mapping[str, float]) -> dict[str, float]:
        """The setting as floats in this env's parameter order, or a SettingError naming the fault."""
        if not isinstance(setting, Mapping):
            raise SettingError(f"{cls.name}: a setting maps parameter names to factors, got {setting!r}")
        unknown = [k for k in setting if k not in cls.parameters]
        if unknown:
            raise SettingError(
                f"{cls.name}: unknown parameter {unknown[0]!r} in setting {dict(setting)}; "
                f"its parameters are {', '.join(cls.parameters)}"
            )
        missing = [k for k in cls.parameters if k not in setting]
        if missing:
            raise SettingError(f"{cls.name}: setting {dict(setting)} is missing parameter {missing[0]!r}")
        checked = {}
        for name in cls.parameters:
            factor = setting[name]
            if (isinstance(factor, bool) or not isinstance(factor, (int, float)) or not math.isfinite(factor)
                    or factor <= 0):
                raise SettingError(f"{cls.name}: factor for {name!r} must be a number > 0, got {factor!r}")
            checked[name] = float(factor)
        return checked

    def set_setting(self, setting: Mapping[str, float]) -> None:
        """Change the dynamics; takes effect from the next reset. Scales from the original values."""
        self.setting = self.check_setting(setting)
        self._write_parameters(self.setting)

    # ------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is None and self._seed is not None:
            seed, self._seed = self._seed, None  # the constructor's seed seeds the first reset
        super().reset(seed=seed)
        base_obs = self._reset_base(seed)
        self._steps = 0
        return self._observe(base_obs, 0.0), {"setting": dict(self.setting)}

    def controls(self, actions) -> np.ndarray:
        """The base env's controls (..., A) for normalised actions (..., A): clipped to [-1, 1]
        (unless the base clips them itself), then mapped onto the control range."""
        # The hot path of every rollout: plain ufuncs, no per-step allocation beyond numpy's own.
        control = np.asarray(actions, dtype=np.float64)
        if not self.base_clips_actions:
            control = np.minimum(np.maximum(control, -1.0), 1.0)
        control = self._action_scale * control
        if self._action_center is not None:
            control += self._action_center
        return control

    def step(self, action):
        base_obs, reward, _, _, info = self.base.step(self.controls(action))
        self._steps += 1
        obs = self._observe(base_obs, info.get("x_velocity", 0.0))
        truncated = self.episode_length is not None and self._steps >= self.episode_length
        return obs, float(reward), False, truncated, info

    # ----------------------------------------------------------- per-env hooks
    def _make_base(self) -> gymnasium.Env:
        raise NotImplementedError

    def _control_range(self) -> tuple[np.ndarray, np.ndarray]:
        space = self.base.action_space
        return space.low.astype(np.float64), space.high.astype(np.float64)

    def _reset_base(self, seed: int | None) -> np.ndarray:
        """Reset the base env; return its observation."""
        return self.base.reset(seed=seed)[0]

    def _read_parameters(self) -> dict[str, Any]:
        raise NotImplementedError

    def _write_parameters(self, setting: dict[str, float]) -> None:
        raise NotImplementedError

    def _observe(self, base_obs: np.ndarray, x_velocity: float) -> np.ndarray:
        """Our observation from the base env's and the forward velocity of the last step."""
        raise NotImplementedError

    def model_parameters(self) -> dict[str, np.ndarray]:
        """The physical parameters the simulator now holds (for checks and logs)."""
        raise NotImplementedError

    # The true dynamics as a batched torch step (obs, action, factors) -> next obs, where the env
    # has one (pendulum); None: planning in the true dynamics runs the env's own simulator.
    true_step: ClassVar[Callable | None] = None

    @staticmethod
    def reward(obs: torch.Tensor, action: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    @classmethod
    def planning_reward(cls, obs: torch.Tensor, action: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        """What the planner sums over its horizon: the reward, where it is charged on the state a
        step leads to (every locomotion env). An env whose reward charges the state before the
        step overrides this, or the horizon's last state would never count (docs/environments.md)."""
        return cls.reward(obs, action, next_obs)
