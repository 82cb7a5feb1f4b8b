"""Returns of candidate action sequences under a model: what the CEM objective evaluates.

A rollout is batched over (envs N, population P, particles R): one tensor program per
horizon step (per group of envs, where the rows of a pass are bounded).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import mujoco
import mujoco.rollout
import numpy as np
import torch

from hpm.specs import particles_problem

RewardFn = Callable[[torch.Tensor, torch.Tensor, torch.Tensor], torch.Tensor]


def env_slices(n: int, rows_per_env: int, max_rows: int) -> list[slice]:
    """Consecutive groups of the N envs with at most `max_rows` rows each, one env at least
    (0: all envs at once): what bounds one pass's memory and keeps it in cache."""
    group = n if max_rows <= 0 else max(1, max_rows // rows_per_env)
    return [slice(i, i + group) for i in range(0, n, group)]


class ModelRollout:
    """Propagate particles through a learned ensemble; particle r uses member r mod E.

    `context` (N, context_dim) is fixed over the horizon, computed from each env's history;
    (N, E, context_dim) gives each member its own (T-MCL's per-member head).
    Env i's sampling noise comes from generators[i], so its returns do not depend on which
    other envs are planned with it. `rows_per_pass` (0: all at once) bounds the rows of one
    forward pass by splitting the envs into groups: on a CPU, activations that fit in cache
    run faster than one huge pass. `dtype` is the number format of the model's MLP (a
    bfloat16 copy is made here, once per rollout, i.e. once per loaded or refitted model).
    """

    def __init__(self, dynamics, reward_fn: RewardFn, particles: int, rows_per_pass: int = 0,
                 dtype: torch.dtype = torch.float32):
        problem = particles_problem(particles, dynamics.ensemble_size)
        if problem:
            raise ValueError(f"planner.particles: {problem}")
        self.dynamics, self.reward_fn, self.particles = dynamics.for_planning(dtype), reward_fn, particles
        self.rows_per_pass = rows_per_pass

    def _to_members(self, x: torch.Tensor) -> torch.Tensor:
        # (N, P, R, d) -> (E, N * P * R/E, d), particle r going to member r % E
        n, p, r, d = x.shape
        e = self.dynamics.ensemble_size
        return x.reshape(n, p, r // e, e, d).permute(3, 0, 1, 2, 4).reshape(e, n * p * (r // e), d)

    def _member_contexts(self, context: torch.Tensor, n: int, p: int) -> torch.Tensor:
        """(N, d) or (N, E, d) in member layout: particle r takes member r % E's context."""
        e, d = self.dynamics.ensemble_size, context.shape[-1]
        per_member = context if context.dim() == 3 else context[:, None].expand(n, e, d)
        return self._to_members(per_member[:, None, None].expand(n, p, self.particles // e, e, d)
                                .reshape(n, p, self.particles, d))

    def _from_members(self, x: torch.Tensor, n: int, p: int) -> torch.Tensor:
        e, _, d = x.shape
        return x.reshape(e, n, p, self.particles // e, d).permute(1, 2, 3, 0, 4).reshape(n, p, self.particles, d)

    @torch.no_grad()
    def returns(self, obs: torch.Tensor, actions: torch.Tensor, context: torch.Tensor,
                generators: Sequence[torch.Generator] | None = None) -> torch.Tensor:
        """Mean return over particles (N, P) of action sequences (N, P, H, A); the mean
        prediction when no generators are given."""
        n, p = actions.shape[:2]
        return torch.cat([
            self._group_returns(obs[g], actions[g], context[g], None if generators is None else generators[g])
            for g in env_slices(n, p * self.particles, self.rows_per_pass)
        ])

    def _group_returns(self, obs, actions, context, generators):
        n, p, horizon, act_dim = actions.shape
        r, obs_dim = self.particles, obs.shape[-1]
        # Rearranged into member layout once; the horizon loop then runs without copies.
        state = self._to_members(obs[:, None, None, :].expand(n, p, r, obs_dim))
        z = self._member_contexts(context, n, p)
        plans = self._to_members(actions[:, :, None].expand(n, p, r, horizon, act_dim).reshape(n, p, r, -1))
        plans = plans.reshape(plans.shape[0], plans.shape[1], horizon, act_dim)
        total = torch.zeros(state.shape[:2], dtype=obs.dtype, device=obs.device)
        sample = generators is not None and self.dynamics.config.probabilistic
        for h in range(horizon):
            noise = None
            if sample:
                noise = self._to_members(torch.stack([
                    torch.randn((p, r, obs_dim), generator=g, dtype=obs.dtype) for g in generators]).to(obs.device))
            next_state = self.dynamics.predict_next(state, plans[:, :, h], z, noise)
            total += self.reward_fn(state, plans[:, :, h], next_state)
            state = next_state
        return self._from_members(total[..., None], n, p)[..., 0].mean(-1)


class TrueRollout:
    """Propagate the true dynamics of each env (a torch step function with its setting)."""

    def __init__(self, step_fn, reward_fn: RewardFn, settings: list[dict[str, float]]):
        self.step_fn, self.reward_fn = step_fn, reward_fn
        names = list(settings[0])
        self.factors = {k: torch.tensor([s[k] for s in settings], dtype=torch.float32) for k in names}

    @torch.no_grad()
    def returns(self, obs, actions, context=None, generators=None):
        n, p, horizon, _ = actions.shape
        factors = {k: v.to(obs)[:, None] for k, v in self.factors.items()}
        state = obs[:, None, :].expand(n, p, obs.shape[-1])
        total = torch.zeros(n, p, dtype=obs.dtype, device=obs.device)
        for h in range(horizon):
            next_state = self.step_fn(state, actions[:, :, h], factors)
            total += self.reward_fn(state, actions[:, :, h], next_state)
            state = next_state
        return total


class SimulatorRollout:
    """Propagate each env's own MuJoCo simulator (its setting applied): the candidates of a
    group of envs in one `mujoco.rollout` call over `threads` MjData, at most
    `rollouts_per_call` candidates per call (it bounds the memory of the states kept: the
    paper's evaluation plans 190 envs x 200 candidates at once).

    `batch` holds one locomotion env per planned env (hpm.envs.locomotion: simulator_states,
    controls, observations). The state is rebuilt from the observation the planner gets;
    each action is held for the env's frame_skip physics steps, as step() does. A candidate
    whose simulation diverges (MuJoCo then resets it to the initial pose, and its "velocity"
    would be the jump) is worth -inf: CEM ranks it last.
    """

    def __init__(self, batch, reward_fn: RewardFn, threads: int = 1, rollouts_per_call: int = 4000):
        self.batch, self.reward_fn = list(batch), reward_fn
        for env in self.batch:
            env.check_simulator_state_layout()  # once, before planning, not per call
        self.frame_skip = self.batch[0].frame_skip
        self.data = [mujoco.MjData(self.batch[0].base.model) for _ in range(max(1, threads))]
        self.rollouts_per_call = rollouts_per_call

    def next_observations(self, obs: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Observations (N, P, H, obs_dim) after each step of action sequences (N, P, H, A) from
        observations (N, obs_dim), and which candidates diverged (N, P)."""
        n, p, horizon, _ = actions.shape
        observed, diverged = [], []
        for g in env_slices(n, p, self.rollouts_per_call):
            envs = self.batch[g]
            start = np.concatenate([env.simulator_states(o[None]) for env, o in zip(envs, obs[g], strict=True)])
            controls = np.stack([env.controls(a) for env, a in zip(envs, actions[g], strict=True)])  # (G, P, H, nu)
            controls = np.repeat(controls.reshape(len(envs) * p, horizon, -1), self.frame_skip, axis=1)
            models = [env.base.model for env in envs for _ in range(p)]
            states, _ = mujoco.rollout.rollout(models, self.data, np.repeat(start, p, axis=0), controls)
            # A reset shows in the state's time (column 0), which restarts from 0; from time 0 it
            # should be (j + 1) timesteps after sub-step j.
            timestep = envs[0].base.model.opt.timestep
            expected = timestep * np.arange(1, states.shape[1] + 1)
            diverged.append((np.abs(states[..., 0] - expected) > timestep / 2).any(-1).reshape(len(envs), p))
            # The state after each env step, then the one before it (the start state first).
            after = states[:, self.frame_skip - 1::self.frame_skip].reshape(len(envs), p, horizon, -1)
            before = np.concatenate([np.broadcast_to(start[:, None, None], (len(envs), p, 1, start.shape[-1])),
                                     after[:, :, :-1]], axis=2)
            observed += [env.observations(after[i], before[i]) for i, env in enumerate(envs)]
        return np.stack(observed), np.concatenate(diverged)

    @torch.no_grad()
    def returns(self, obs, actions, context=None, generators=None):
        n, p = actions.shape[:2]
        plans = actions.detach().double().cpu()
        next_obs, diverged = self.next_observations(obs.detach().double().cpu().numpy(), plans.numpy())
        next_obs = torch.as_tensor(next_obs)
        first = obs.detach().double().cpu()[:, None, None].expand(n, p, 1, obs.shape[-1])
        returns = self.reward_fn(torch.cat([first, next_obs[:, :, :-1]], dim=2), plans, next_obs).sum(-1)
        returns[torch.as_tensor(diverged)] = -torch.inf
        return returns.to(dtype=obs.dtype, device=obs.device)
