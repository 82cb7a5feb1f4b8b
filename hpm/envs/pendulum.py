"""Pendulum-v1 with scaled mass and length, starting from the hanging position."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import torch

from hpm.envs.base import PerturbedEnv


class PendulumEnv(PerturbedEnv):
    name = "pendulum"
    max_torque = 2.0
    base_clips_actions = True  # Pendulum-v1 clips the torque to [-2, 2], i.e. the action to [-1, 1]
    # Pendulum-v1's constants, for the analytic dynamics below (a test checks them against the env).
    gravity, dt, max_speed, original_mass, original_length = 10.0, 0.05, 8.0, 1.0, 1.0
    # The hanging start: angle uniform in start_angles (pi is straight down), speed in +-start_speed.
    start_angles, start_speed = (7 * math.pi / 8, 9 * math.pi / 8), 0.2

    def _make_base(self):
        return gymnasium.make("Pendulum-v1").unwrapped

    def _reset_base(self, seed):
        base_obs = self.base.reset(seed=seed)[0]
        # Hanging start, as in the baselines (a swing-up task), not Pendulum-v1's uniform angle.
        rng = self.base.np_random
        self.base.state = np.array(
            [rng.uniform(*self.start_angles), rng.uniform(-self.start_speed, self.start_speed)], dtype=np.float64
        )
        return base_obs

    def _read_parameters(self):
        return {"m": float(self.base.m), "l": float(self.base.l)}

    def _write_parameters(self, setting):
        # Pendulum-v1's step reads the plain attributes m and l.
        self.base.m = self._original["m"] * setting["mass"]
        self.base.l = self._original["l"] * setting["length"]

    def _observe(self, base_obs, x_velocity):
        # From the float64 state, not Pendulum-v1's float32 observation, so the reward is exact.
        state = self.base.state  # indexing, not unpacking: this runs every step
        return np.array([math.cos(state[0]), math.sin(state[0]), state[1]], dtype=np.float64)

    def model_parameters(self):
        return {"mass": np.array([self.base.m]), "length": np.array([self.base.l])}

    @staticmethod
    def reward(obs, action, next_obs):
        # Pendulum-v1's cost is on the state before the step and the clipped torque.
        theta = torch.atan2(obs[..., 1], obs[..., 0])
        torque = PendulumEnv.max_torque * action[..., 0].clamp(-1.0, 1.0)
        return -(theta**2 + 0.1 * obs[..., 2] ** 2 + 0.001 * torque**2)

    @staticmethod
    def planning_reward(obs, action, next_obs):
        # The cost charged on the state the step leads to: summed over a horizon, this is the exact
        # return less the first state's cost (the same for every plan) plus the last state's,
        # which the exact return never sees (docs/environments.md, "The planner's reward").
        return PendulumEnv.reward(next_obs, action, next_obs)

    @staticmethod
    def true_step(obs, action, factors):
        """Pendulum-v1's step in torch, batched: the true simulator for `true_dynamics` planning.

        `factors` maps "mass" and "length" to scale factors broadcastable against obs[..., 0].
        """
        cls = PendulumEnv
        theta = torch.atan2(obs[..., 1], obs[..., 0])
        mass = cls.original_mass * factors["mass"]
        length = cls.original_length * factors["length"]
        torque = cls.max_torque * action[..., 0].clamp(-1.0, 1.0)
        acceleration = 3 * cls.gravity / (2 * length) * torch.sin(theta) + 3.0 / (mass * length**2) * torque
        theta_dot = (obs[..., 2] + acceleration * cls.dt).clamp(-cls.max_speed, cls.max_speed)
        theta = theta + theta_dot * cls.dt
        return torch.stack([torch.cos(theta), torch.sin(theta), theta_dot], dim=-1)
