"""The five MuJoCo v5 locomotion envs with scaled link masses and joint dampings.

Observations are ``[x_velocity, <the v5 env's own observation>]``, where ``x_velocity``
is the finite-difference forward velocity that the v5 reward uses, produced by the last
action. With it the reward is an exact function of (action, next_obs), unlike the
baselines' planner rewards, which read the velocity stored in the previous observation.
The v5 envs are configured so that they never terminate and their reward has no term
that the observation cannot express (contact costs are off).
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile
from pathlib import Path
from typing import Any, ClassVar

import gymnasium
import mujoco
import numpy as np
import torch

from hpm.envs.base import PerturbedEnv
from hpm.io import atomic_path


def _action_cost(action: torch.Tensor, scale: float) -> torch.Tensor:
    control = scale * action.clamp(-1.0, 1.0)
    return (control**2).sum(dim=-1)


def _stock_model_file(name: str) -> Path:
    return Path(os.path.dirname(gymnasium.__file__), "envs", "mujoco", "assets", name)


def _without_total_mass(name: str, total_mass: float) -> str:
    """A copy of the stock model file `name` without its compiler's settotalmass="<total_mass>",
    which MuJoCo deprecates (and says so on every compile): the caller applies the total mass to
    the compiled model instead (mj_setTotalmass, then mj_setConst), which gives the same masses
    and inertias bit for bit. The copy sits in the temporary folder under the stock file's
    digest, written atomically, so concurrent jobs share it (and two that write it at once each
    rename their own copy: `shared` keeps either from removing the other's temporary)."""
    text = _stock_model_file(name).read_text()
    attribute = f' settotalmass="{total_mass:g}"'
    if text.count(attribute) != 1:
        raise RuntimeError(f"{name}: expected one {attribute.strip()} in gymnasium's model file")
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    path = Path(tempfile.gettempdir(), f"hpm-{Path(name).stem}-{digest}.xml")
    if not path.exists():
        with atomic_path(path, shared=True) as tmp:
            Path(tmp).write_text(text.replace(attribute, ""))
    return str(path)


class LocomotionEnv(PerturbedEnv):
    gym_id: ClassVar[str]
    gym_kwargs: ClassVar[dict[str, Any]] = {}
    control_scale: ClassVar[float] = 1.0
    extra_observation_dims = 1  # the x-velocity
    # (stock model file, its total mass) where the stock file sets the total mass by the deprecated
    # compiler attribute: the model is compiled without it and the mass applied afterwards.
    stock_total_mass: ClassVar[tuple[str, float] | None] = None

    def _make_base(self):
        kwargs = dict(self.gym_kwargs)
        if self.stock_total_mass is not None:
            kwargs["xml_file"] = _without_total_mass(*self.stock_total_mass)
        base = gymnasium.make(self.gym_id, **kwargs).unwrapped
        if self.stock_total_mass is not None:
            mujoco.mj_setTotalmass(base.model, self.stock_total_mass[1])
            mujoco.mj_setConst(base.model, base.data)
        ctrl_range = base.model.actuator_ctrlrange
        if not np.allclose(ctrl_range, [[-self.control_scale, self.control_scale]] * len(ctrl_range)):
            raise RuntimeError(f"{self.name}: unexpected control range {ctrl_range.tolist()} in {self.gym_id}")
        return base

    def _control_range(self):
        # float64 from the model: the action space's float32 bounds are not exactly 0.4
        ctrl_range = self.base.model.actuator_ctrlrange
        return ctrl_range[:, 0].copy(), ctrl_range[:, 1].copy()

    def _read_parameters(self):
        return self.model_parameters()  # before any setting is written: the original values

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

    # ------------------------------------ the simulator as a batched model (true_dynamics)
    # States are MuJoCo's full physics states, which for these models are [time, qpos, qvel]
    # (no actuator activations, mocap bodies, user data or plugins): `mujoco.rollout`'s layout.
    observation_velocity_clip: ClassVar[float | None] = None  # the base observation clips qvel (Hopper)

    @property
    def frame_skip(self) -> int:
        return self.base.frame_skip

    def check_simulator_state_layout(self) -> None:
        """Refuse a model whose full physics state holds more than [time, qpos, qvel]."""
        model = self.base.model
        if mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS) != 1 + model.nq + model.nv:
            raise RuntimeError(f"{self.name}: the full physics state is more than [time, qpos, qvel]")

    @property
    def _hidden_positions(self) -> int:
        """Leading qpos entries the observation leaves out (x, and y where the root is free)."""
        model = self.base.model
        return model.nq + model.nv - self.base.observation_space.shape[0]

    def simulator_states(self, obs: np.ndarray) -> np.ndarray:
        """Full physics states (B, nstate) with observations obs (B, obs_dim). The positions the
        observation leaves out are set to 0: on the flat, unbounded floor the dynamics do not
        depend on them. Hopper's observation clips velocities to +-10, so there the state is
        that of the clipped observation."""
        model, hidden = self.base.model, self._hidden_positions
        shown = model.nq - hidden
        states = np.zeros((len(obs), 1 + model.nq + model.nv))
        states[:, 1 + hidden:1 + model.nq] = obs[:, 1:1 + shown]
        states[:, 1 + model.nq:] = obs[:, 1 + shown:1 + shown + model.nv]
        return states

    def x_positions(self, states: np.ndarray) -> np.ndarray:
        """The x position (...,) whose change the v5 reward calls the forward velocity: qpos[0]."""
        return states[..., 1]

    def observations(self, states: np.ndarray, previous_states: np.ndarray) -> np.ndarray:
        """Our observations (..., obs_dim) in full physics states (..., nstate) reached one env
        step after previous_states, as step() would return them. Exactly so for HalfCheetah,
        Hopper and Swimmer; Ant-v5 and Humanoid-v5 take the positions for their forward velocity
        from the kinematics of mj_step's last sub-step, one sub-step behind the state, so there the
        x-velocity differs by about 1e-2 (the rest of the observation is exact)."""
        model = self.base.model
        qpos, qvel = states[..., 1:1 + model.nq], states[..., 1 + model.nq:]
        if self.observation_velocity_clip is not None:
            qvel = np.clip(qvel, -self.observation_velocity_clip, self.observation_velocity_clip)
        x_velocity = (self.x_positions(states) - self.x_positions(previous_states)) / self.base.dt
        return np.concatenate([x_velocity[..., None], qpos[..., self._hidden_positions:], qvel], axis=-1)


class HalfCheetahEnv(LocomotionEnv):
    name = "halfcheetah"
    gym_id = "HalfCheetah-v5"
    stock_total_mass = ("half_cheetah.xml", 14.0)

    @staticmethod
    def reward(obs, action, next_obs):
        return next_obs[..., 0] - 0.1 * _action_cost(action, 1.0)


class SwimmerEnv(LocomotionEnv):
    name = "swimmer"
    gym_id = "Swimmer-v5"

    @staticmethod
    def reward(obs, action, next_obs):
        return next_obs[..., 0] - 1e-4 * _action_cost(action, 1.0)


class HopperEnv(LocomotionEnv):
    name = "hopper"
    gym_id = "Hopper-v5"
    observation_velocity_clip = 10.0  # Hopper-v5's observation: clip(qvel, -10, 10)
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

    @functools.cached_property
    def _kinematics_data(self) -> mujoco.MjData:
        """Scratch data for x_positions' forward kinematics, made on first use."""
        return mujoco.MjData(self.base.model)

    def x_positions(self, states):
        """Humanoid-v5's forward velocity is that of the centre of mass: forward kinematics per state."""
        model = self.base.model
        data, flat = self._kinematics_data, states.reshape(-1, states.shape[-1])
        weights = model.body_mass / model.body_mass.sum()
        centre = np.empty(len(flat))
        for i, state in enumerate(flat):
            mujoco.mj_setState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
            mujoco.mj_kinematics(model, data)
            centre[i] = weights @ data.xipos[:, 0]
        return centre.reshape(states.shape[:-1])

    @staticmethod
    def reward(obs, action, next_obs):
        low, high = SlimHumanoidEnv.healthy_z_range
        z = next_obs[..., 1]
        alive = ((z > low) & (z < high)).to(next_obs.dtype)
        return 1.25 * next_obs[..., 0] + 5.0 * alive - 0.1 * _action_cost(action, SlimHumanoidEnv.control_scale)
