"""Returns: MPC episodes in every test (and training) setting, all envs planned together; and
the returns of the random-action episodes the collect stage recorded."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import torch

from hpm import catalog
from hpm.interaction import make_envs, run_episodes
from hpm.planning.mpc import MPC, objective_factory
from hpm.precision import precision_name
from hpm.seeding import derive_seed
from hpm.settings import setting_id
from hpm.specs import CEMConfig


def evaluate_returns(env_name: str, method: str, seed: int, base_seed: int, splits: dict[str, Sequence[dict]],
                     episodes_per_setting: int, episode_length: int, planner: CEMConfig, history_length: int,
                     backend: str = "model", world=None, particles: int = 20, rows_per_pass: int = 0,
                     device: torch.device | str = "cpu", planner_dtype: torch.dtype = torch.float32) -> pd.DataFrame:
    """One row per episode: env, method, seed, split, setting, episode, return, planner_precision.

    `backend` (hpm.catalog.PLANNER_BACKENDS): plan in the trained WorldModel `world`, or in the
    true dynamics ("simulator", no world). Planning runs on `device`, the model's MLP in
    `planner_dtype` (the simulator's precision is its own).
    """
    jobs = [(split, s, k) for split, settings in splits.items() for s in settings for k in range(episodes_per_setting)]
    settings = [s for _, s, _ in jobs]
    rng = np.random.default_rng(derive_seed(base_seed, "returns", env_name, method, seed))
    seeds = [int(x) for x in rng.integers(2**31, size=len(jobs))]
    world = world.to(device) if world is not None else None
    factory = objective_factory(backend, env_name, settings, world, particles, rows_per_pass, planner_dtype)
    batch = make_envs(env_name, settings, episode_length)
    policy = MPC(factory, planner, batch[0].action_space.shape[0], device)
    episodes = run_episodes(batch, policy, seeds, history_length)
    precision = precision_name(planner_dtype) if backend == "model" else backend
    return pd.DataFrame([
        {"env": env_name, "method": method, "seed": seed, "split": split, "setting": setting_id(s), "episode": k,
         "return": float(e.rewards.sum()), "planner_precision": precision}
        for (split, s, k), e in zip(jobs, episodes, strict=True)
    ])


def random_action_returns(files) -> pd.DataFrame:
    """One row per random-action episode of held-out or test data (hpm.data.episodes.Episodes),
    in the returns' columns: method catalog.RANDOM, seed 0, the data's split."""
    rows = []
    for data in files:
        for episode in np.unique(data.episode):
            rows.append({"env": data.env, "method": catalog.RANDOM, "seed": 0, "split": data.split,
                         "setting": setting_id(data.setting), "episode": int(episode),
                         "return": float(data.rewards[data.episode == episode].sum())})
    return pd.DataFrame(rows)
