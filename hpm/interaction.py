"""The one episode loop: a policy acting in a batch of envs, one episode per env, all advanced
together. Random-action collection (RandomPolicy), training's MPC episodes and evaluation's
(hpm.planning.mpc.MPC) all run it.

A policy has `reset(seeds)` (start one episode per env) and `act(obs, histories, log_factors)`
-> actions (N, A) as a CPU tensor; histories are the last K (delta s, a) pairs, zeros before
the first step.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import torch

from hpm import envs
from hpm.data.episodes import ARRAY_FIELDS, Episodes
from hpm.envs import PerturbedEnv
from hpm.seeding import derive_seed
from hpm.settings import setting_id


def make_envs(env_name: str, settings: Sequence[Mapping[str, float]], episode_length: int) -> list[PerturbedEnv]:
    """One env per setting, each ending its episodes after `episode_length` steps: built once
    per job (or iteration), read for its action size, and run by run_episodes."""
    return [envs.make(env_name, s, episode_length=episode_length) for s in settings]


def run_episodes(batch: Sequence[PerturbedEnv], policy, seeds: Sequence[int], history_length: int,
                 split: str = "mpc") -> list[Episodes]:
    """One closed-loop episode in each env of `batch` (make_envs), all advanced together; env i
    reset with seeds[i]."""
    env_name, episode_length = batch[0].name, batch[0].episode_length
    if episode_length is None:
        raise ValueError(f"{env_name}: run_episodes needs envs with an episode length (make_envs)")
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
    if not all(s[3] for s in steps):  # every env's own time limit ends the episode here
        raise RuntimeError(f"{env_name}: an episode did not end after {episode_length} steps")
    return [
        Episodes(env=env_name, split=split, setting=env.setting, seed=int(seed),
                 observations=record["obs"][i], actions=record["act"][i], rewards=record["rew"][i],
                 next_observations=record["next"][i], episode=np.zeros(episode_length, dtype=np.int64),
                 timestep=np.arange(episode_length, dtype=np.int64))
        for i, (env, seed) in enumerate(zip(batch, seeds, strict=True))
    ]


class RandomPolicy:
    """Uniform random actions in [-1, 1], drawn beforehand: actions[i] is episode i's (L, A)."""

    def __init__(self, actions: np.ndarray):
        self.actions = actions

    def reset(self, seeds: Sequence[int]) -> None:
        if len(seeds) != len(self.actions):
            raise ValueError(f"random policy drawn for {len(self.actions)} episodes, asked for {len(seeds)}")
        self.t = 0

    def act(self, obs: torch.Tensor, histories: torch.Tensor, log_factors: torch.Tensor) -> torch.Tensor:
        actions = torch.from_numpy(self.actions[:, self.t])  # float64: the drawn values, unrounded
        self.t += 1
        return actions


def collect_random_episodes(env_name: str, split: str, setting: dict[str, float], num_episodes: int,
                            episode_length: int, base_seed: int) -> Episodes:
    """Uniform random-action episodes in one setting, seeded from (base_seed, env, split, setting)."""
    if num_episodes <= 0:
        raise ValueError(f"num_episodes must be > 0, got {num_episodes}")
    seed = derive_seed(base_seed, "collect", env_name, split, setting_id(setting))
    rng = np.random.default_rng(seed)
    batch = make_envs(env_name, [setting] * num_episodes, episode_length)
    act_dim = batch[0].action_space.shape[0]
    reset_seeds, actions = [], []
    for _ in range(num_episodes):  # per episode: its reset seed, then its actions
        reset_seeds.append(int(rng.integers(2**31)))
        actions.append(rng.uniform(-1.0, 1.0, size=(episode_length, act_dim)))
    episodes = run_episodes(batch, RandomPolicy(np.stack(actions)), reset_seeds, history_length=1, split=split)
    columns = {name: np.concatenate([getattr(e, name) for e in episodes]) for name in ARRAY_FIELDS}
    columns["episode"] = np.repeat(np.arange(num_episodes, dtype=np.int64), episode_length)
    return Episodes(env=env_name, split=split, setting=episodes[0].setting, seed=seed, **columns)
