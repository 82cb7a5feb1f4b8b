"""Model-predictive control of many environments at once (its episodes: hpm.interaction).

Each env step: for all N envs together, build the planner's objective from the current
observations and histories, optimise (CEM, or iCEM by `planner.kind`), apply the first action
(CEM: of the mean; iCEM: of the best sequence seen, or of the mean by `planner.execute`), shift
the mean by one step as the next warm start (and iCEM's elites, which join the next step's
first iteration).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch

from hpm import envs
from hpm.catalog import PLANNER_BACKENDS
from hpm.planning import icem
from hpm.planning.cem import optimize, shift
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
        self.elites: torch.Tensor | None = None  # iCEM's elites of the last step, shifted
        self.plan: torch.Tensor | None = None  # the sequences (N, H, A) whose first actions were applied

    def reset(self, seeds: Sequence[int]) -> None:
        """Start N new episodes; env i's samples (CEM's and the model's) come from a generator
        seeded with seeds[i], so planning env i alone or with others gives the same actions."""
        self.generators = [torch.Generator().manual_seed(int(s)) for s in seeds]
        self.solution = torch.zeros(len(seeds), self.cem.horizon, self.act_dim, device=self.device)
        self.elites = None

    def act(self, obs: torch.Tensor, histories: torch.Tensor, log_factors: torch.Tensor) -> torch.Tensor:
        """The first actions (N, A), on the CPU, for observations, histories and factors on any device."""
        obs, histories, log_factors = (x.to(self.device) for x in (obs, histories, log_factors))
        objective = self.objective_factory(obs, histories, log_factors, self.generators)
        if self.cem.kind == "icem":
            result = icem.optimize(objective, self.solution, self.cem, self.generators, self.elites)
            self.plan = result.best if self.cem.execute == "best" else result.mean
            mean, self.elites = result.mean, shift(result.elites)
        else:
            self.plan = mean = optimize(objective, self.solution, self.cem, self.generators)
        self.solution = shift(mean)
        return self.plan[:, 0].cpu()


class ModelObjectiveFactory:
    """The planner's objective in the learned model (an ObjectiveFactory), its MLP in `dtype`
    (hpm.precision); `rollout` is what each candidate batch goes through (benchmarks time it)."""

    def __init__(self, world, env_name: str, particles: int, rows_per_pass: int = 0,
                 dtype: torch.dtype = torch.float32):
        self.world = world
        self.rollout = ModelRollout(world.dynamics, envs.env_class(env_name).planning_reward, particles,
                                    rows_per_pass, dtype)

    def __call__(self, obs, histories, log_factors, generators):
        z = self.world.online_context(obs, histories, log_factors)
        return lambda actions: self.rollout.returns(obs, actions, z, generators)


def objective_factory(backend: str, env_name: str, settings: list[dict[str, float]], world=None,
                      particles: int = 20, rows_per_pass: int = 0,
                      dtype: torch.dtype = torch.float32) -> ObjectiveFactory:
    """The planner's objective in one of hpm.catalog.PLANNER_BACKENDS: the learned `world` model
    ("model"), or the true dynamics of each env's setting ("simulator", no world)."""
    if backend == "simulator":
        if world is not None:
            raise ValueError("the simulator backend plans in the true dynamics: it takes no world model")
        return true_objective_factory(env_name, settings)
    if backend == "model":
        if world is None:
            raise ValueError("the model backend needs a trained world model")
        return ModelObjectiveFactory(world, env_name, particles, rows_per_pass, dtype)
    raise ValueError(f"planner backend {backend!r} is not one of {', '.join(PLANNER_BACKENDS)}")


def true_objective_factory(env_name: str, settings: list[dict[str, float]]) -> ObjectiveFactory:
    """Planning in the true dynamics of each env's setting: pendulum's torch step, or the MuJoCo
    envs' own simulators (batched `mujoco.rollout`, on as many threads as torch uses)."""
    cls = envs.env_class(env_name)
    if cls.true_step is not None:
        rollout = TrueRollout(cls.true_step, cls.planning_reward, settings)
    else:
        simulators = [envs.make(env_name, s) for s in settings]
        rollout = SimulatorRollout(simulators, cls.planning_reward, torch.get_num_threads())
    return lambda obs, histories, log_factors, generators: (lambda actions: rollout.returns(obs, actions))
