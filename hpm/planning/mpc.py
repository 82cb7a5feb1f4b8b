"""Model-predictive control of many environments at once, and the episodes it produces.

Each env step: for all N envs together, build the CEM objective from the current
observations and histories, optimise, apply the first action, shift the solution by one
step as the next warm start.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import torch

from hpm import envs
from hpm.data.episodes import Episodes
from hpm.planning.cem import optimize
from hpm.planning.rollouts import ModelRollout, SimulatorRollout, TrueRollout
from hpm.specs import CEMConfig

# (obs (N, D), histories (N, K, d), log_factors (N, p), one generator per env)
#   -> objective over (N, P, H, A); env i's randomness comes from generator i alone
ObjectiveFactory = Callable[[torch.Tensor, torch.Tensor, torch.Tensor, Sequence[torch.Generator]],
                            Callable[[torch.Tensor], torch.Tensor]]


class MPC:
    def __init__(self, objective_factory: ObjectiveFactory, cem: CEMConfig, act_dim: int,
                 device: torch.device | str = "cpu"):
        self.objective_factory, self.cem, self.act_dim = objective_factory, cem, act_dim
        self.device = torch.device(device)
        self.generators: list[torch.Generator] = []
        self.solution: torch.Tensor | None = None

    def reset(self, seeds: Sequence[int]) -> None:
        """Start N new episodes; env i's samples (CEM's and the model's) come from a generator
        seeded with seeds[i], so planning env i alone or with others gives the same actions."""
        self.generators = [torch.Generator().manual_seed(int(s)) for s in seeds]
        self.solution = torch.zeros(len(seeds), self.cem.horizon, self.act_dim, device=self.device)

    def act(self, obs: torch.Tensor, histories: torch.Tensor, log_factors: torch.Tensor) -> torch.Tensor:
        """The first actions (N, A), on the CPU, for observations, histories and factors on any device."""
        obs, histories, log_factors = (x.to(self.device) for x in (obs, histories, log_factors))
        objective = self.objective_factory(obs, histories, log_factors, self.generators)
        solution = optimize(objective, self.solution, self.cem, self.generators)
        self.solution = torch.cat([solution[:, 1:], torch.zeros_like(solution[:, :1])], dim=1)
        return solution[:, 0].cpu()


def model_objective_factory(world, env_name: str, particles: int, rows_per_pass: int = 0,
                            dtype: torch.dtype = torch.float32) -> ObjectiveFactory:
    """The CEM objective in the learned model, its MLP in `dtype` (hpm.precision)."""
    reward_fn = envs.env_class(env_name).reward
    rollout = ModelRollout(world.dynamics, reward_fn, particles, rows_per_pass, dtype)

    def factory(obs, histories, log_factors, generators):
        z = world.online_context(obs, histories, log_factors)
        return lambda actions: rollout.returns(obs, actions, z, generators)

    factory.rollout = rollout  # what the planner calls, for benchmarks that time it
    return factory


def true_objective_factory(env_name: str, settings: list[dict[str, float]]) -> ObjectiveFactory:
    """Planning in the true dynamics of each env's setting: pendulum's torch step, or the MuJoCo
    envs' own simulators (batched `mujoco.rollout`, on as many threads as torch uses)."""
    cls = envs.env_class(env_name)
    if hasattr(cls, "true_step"):
        rollout = TrueRollout(cls.true_step, cls.reward, settings)
    else:
        rollout = SimulatorRollout([envs.make(env_name, s) for s in settings], cls.reward, torch.get_num_threads())
    return lambda obs, histories, log_factors, generators: (lambda actions: rollout.returns(obs, actions))


def run_episodes(env_name: str, settings: Sequence[dict[str, float]], episode_length: int, policy: MPC,
                 seeds: Sequence[int], history_length: int, split: str = "mpc") -> list[Episodes]:
    """One closed-loop episode per setting, all envs advanced together; env i reset with seeds[i]."""
    batch = [envs.make(env_name, s, episode_length=episode_length) for s in settings]
    n = len(batch)
    obs = np.stack([env.reset(seed=int(seed))[0] for env, seed in zip(batch, seeds, strict=True)])
    obs_dim, act_dim = obs.shape[1], batch[0].action_space.shape[0]
    histories = np.zeros((n, history_length, obs_dim + act_dim))
    log_factors = torch.as_tensor(np.log([list(env.setting.values()) for env in batch]), dtype=torch.float32)
    policy.reset(seeds)
    record = {k: np.zeros((n, episode_length) + shape) for k, shape in
              (("obs", (obs_dim,)), ("act", (act_dim,)), ("next", (obs_dim,)), ("rew", ()))}
    for t in range(episode_length):
        actions = policy.act(torch.as_tensor(obs, dtype=torch.float32),
                             torch.as_tensor(histories, dtype=torch.float32), log_factors).double().numpy()
        actions = np.clip(actions, -1.0, 1.0)
        steps = [env.step(a) for env, a in zip(batch, actions, strict=True)]
        next_obs = np.stack([s[0] for s in steps])
        record["obs"][:, t], record["act"][:, t], record["next"][:, t] = obs, actions, next_obs
        record["rew"][:, t] = [s[1] for s in steps]
        histories = np.concatenate([histories[:, 1:], np.concatenate([next_obs - obs, actions], -1)[:, None]], 1)
        obs = next_obs
    return [
        Episodes(env=env_name, split=split, setting=env.setting, seed=int(seed),
                 observations=record["obs"][i], actions=record["act"][i], rewards=record["rew"][i],
                 next_observations=record["next"][i], episode=np.zeros(episode_length, dtype=np.int64),
                 timestep=np.arange(episode_length, dtype=np.int64))
        for i, (env, seed) in enumerate(zip(batch, seeds, strict=True))
    ]
