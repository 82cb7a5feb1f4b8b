"""The five MuJoCo v5 locomotion envs with scaled link masses and joint dampings.

Observations are ``[x_velocity, <the v5 env's own observation>]``, where ``x_velocity``
is the finite-difference forward velocity that the v5 reward uses, produced by the last
action. With it the reward is an exact function of (action, next_obs), unlike the
baselines' planner rewards, which read the velocity stored in the previous observation.
The v5 envs are configured so that they never terminate and their reward has no term
that the observation cannot express (contact costs are off).
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium
import mujoco
import numpy as np
import torch

from hpm.envs.base import PerturbedEnv


def _action_cost(action: torch.Tensor, scale: float) -> torch.Tensor:
    control = scale * action.clamp(-1.0, 1.0)
    return (control**2).sum(dim=-1)


class LocomotionEnv(PerturbedEnv):
    gym_id: ClassVar[str]
    gym_kwargs: ClassVar[dict[str, Any]] = {}
    control_scale: ClassVar[float] = 1.0
    extra_observation_dims = 1  # the x-velocity

    def _make_base(self):
        base = gymnasium.make(self.gym_id, **self.gym_kwargs).unwrapped
        ctrl_range = base.model.actuator_ctrlrange
        if not np.allclose(ctrl_range, [[-self.control_scale, self.control_scale]] * len(ctrl_range)):
            raise RuntimeError(f"{self.name}: unexpected control range {ctrl_range.tolist()} in {self.gym_id}")
        return base

    def _control_range(self):
        # float64 from the model: the action space's float32 bounds are not exactly 0.4
        ctrl_range = self.base.model.actuator_ctrlrange
        return ctrl_range[:, 0].copy(), ctrl_range[:, 1].copy()

    def _read_parameters(self):
        model = self.base.model
        return {
            "body_mass": model.body_mass.copy(),
            "body_inertia": model.body_inertia.copy(),
            "dof_damping": model.dof_damping.copy(),
        }

    def mass_factors(self, setting: dict[str, float]) -> np.ndarray:
        """Per-body mass factor; every body by default."""
        return np.full(self.base.model.nbody, setting["mass"])

    def damping_factors(self, setting: dict[str, float]) -> np.ndarray:
        """Per-dof damping factor; every dof where the env has a damping parameter."""
        return np.full(self.base.model.nv, setting.get("damping", 1.0))

    def _write_parameters(self, setting):
        model, original = self.base.model, self._original
        mass = self.mass_factors(setting)
        model.body_mass[:] = original["body_mass"] * mass
        model.body_inertia[:] = original["body_inertia"] * mass[:, None]  # inertia scales with mass
        model.dof_damping[:] = original["dof_damping"] * self.damping_factors(setting)
        mujoco.mj_setConst(model, self.base.data)  # recompute the constants derived from masses

    def _observe(self, base_obs, x_velocity):
        return np.concatenate(([x_velocity], base_obs))

    def model_parameters(self):
        model = self.base.model
        return {
            "body_mass": model.body_mass.copy(),
            "body_inertia": model.body_inertia.copy(),
            "dof_damping": model.dof_damping.copy(),
        }


class HalfCheetahEnv(LocomotionEnv):
    name = "halfcheetah"
    default_episode_length = 1000
    gym_id = "HalfCheetah-v5"

    @staticmethod
    def reward(obs, action, next_obs):
        return next_obs[..., 0] - 0.1 * _action_cost(action, 1.0)


class SwimmerEnv(LocomotionEnv):
    name = "swimmer"
    default_episode_length = 500
    gym_id = "Swimmer-v5"

    @staticmethod
    def reward(obs, action, next_obs):
        return next_obs[..., 0] - 1e-4 * _action_cost(action, 1.0)


class HopperEnv(LocomotionEnv):
    name = "hopper"
    default_episode_length = 500
    gym_id = "Hopper-v5"
    # Always healthy: no termination and a constant alive bonus of 1, as in the baselines.
    gym_kwargs = {
        "terminate_when_unhealthy": False,
        "healthy_state_range": (-np.inf, np.inf),
        "healthy_z_range": (-np.inf, np.inf),
        "healthy_angle_range": (-np.inf, np.inf),
    }

    @staticmethod
    def reward(obs, action, next_obs):
        return next_obs[..., 0] + 1.0 - 1e-3 * _action_cost(action, 1.0)


class AntEnv(LocomotionEnv):
    name = "ant"
    default_episode_length = 1000
    gym_id = "Ant-v5"
    # The baselines' Ant reward: x-velocity - 0.005 |a|^2 + 0.05 (alive), no contact terms.
    gym_kwargs = {
        "terminate_when_unhealthy": False,
        "ctrl_cost_weight": 0.005,
        "contact_cost_weight": 0.0,
        "healthy_reward": 0.05,
        "include_cfrc_ext_in_observation": False,
    }
    healthy_z_range = (0.2, 1.0)  # Ant-v5's default
    front_leg_bodies = slice(2, 8)  # front_left_leg, aux_1, foot; front_right_leg, aux_2, foot
    back_leg_bodies = slice(8, 14)  # back_leg, aux_3, foot; right_back_leg, aux_4, foot

    def mass_factors(self, setting):
        factors = np.ones(self.base.model.nbody)
        factors[self.front_leg_bodies] = setting["mass"]
        factors[self.back_leg_bodies] = 1.0 / setting["mass"]
        return factors

    @staticmethod
    def reward(obs, action, next_obs):
        low, high = AntEnv.healthy_z_range
        z = next_obs[..., 1]
        healthy = torch.isfinite(next_obs).all(dim=-1) & (z >= low) & (z <= high)
        return next_obs[..., 0] + 0.05 * healthy.to(next_obs.dtype) - 0.005 * _action_cost(action, 1.0)


class SlimHumanoidEnv(LocomotionEnv):
    name = "slim_humanoid"
    default_episode_length = 1000
    gym_id = "Humanoid-v5"
    control_scale = 0.4
    # Slim: qpos[2:] and qvel only (no com inertia, com velocity, actuator or contact forces).
    gym_kwargs = {
        "terminate_when_unhealthy": False,
        "contact_cost_weight": 0.0,
        "include_cinert_in_observation": False,
        "include_cvel_in_observation": False,
        "include_qfrc_actuator_in_observation": False,
        "include_cfrc_ext_in_observation": False,
    }
    healthy_z_range = (1.0, 2.0)  # Humanoid-v5's default: alive bonus 5 while 1 < z < 2

    @staticmethod
    def reward(obs, action, next_obs):
        low, high = SlimHumanoidEnv.healthy_z_range
        z = next_obs[..., 1]
        alive = ((z > low) & (z < high)).to(next_obs.dtype)
        return 1.25 * next_obs[..., 0] + 5.0 * alive - 0.1 * _action_cost(action, SlimHumanoidEnv.control_scale)
