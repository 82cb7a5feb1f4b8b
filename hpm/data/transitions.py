"""Transitions as the models see them: (s, a, s') with the history of the K steps before.

The history at step t holds the pairs (s_{t'+1} - s_{t'}, a_{t'}) for t' = t-K .. t-1,
oldest first, zero-padded at the start of an episode (docs/upstream.md: K = 10).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from hpm.data.episodes import Episodes, steps_in_episode


def episode_histories(observations: np.ndarray, actions: np.ndarray, next_observations: np.ndarray,
                      episode: np.ndarray, history_length: int) -> np.ndarray:
    """(T, K, obs_dim + act_dim) histories for every transition of consecutive episodes."""
    pairs = np.concatenate([next_observations - observations, actions], axis=-1)
    histories = np.zeros((len(pairs), history_length, pairs.shape[1]), dtype=pairs.dtype)
    step_in_episode = steps_in_episode(episode)
    for lag in range(1, history_length + 1):
        valid = step_in_episode >= lag  # the pair `lag` steps back is in the same episode
        histories[valid, history_length - lag] = pairs[np.flatnonzero(valid) - lag]
    return histories


@dataclass
class TransitionSet:
    """Every transition of a list of episode files, with history and labels."""

    observations: torch.Tensor       # (T, obs_dim)
    actions: torch.Tensor            # (T, act_dim)
    next_observations: torch.Tensor  # (T, obs_dim)
    histories: torch.Tensor          # (T, K, obs_dim + act_dim)
    trajectory: torch.Tensor         # (T,) a unique index per episode
    setting_index: torch.Tensor      # (T,) index into `settings`
    log_factors: torch.Tensor        # (T, n_params) log scale factors of the true setting
    timestep: torch.Tensor           # (T,)
    settings: list[dict[str, float]]

    def __len__(self) -> int:
        return len(self.observations)

    def to(self, device: torch.device | str) -> TransitionSet:
        """The same transitions with every tensor on `device`."""
        return dataclasses.replace(self, **{f.name: getattr(self, f.name).to(device) for f in dataclasses.fields(self)
                                            if isinstance(getattr(self, f.name), torch.Tensor)})

    @property
    def num_trajectories(self) -> int:
        return int(self.trajectory.max()) + 1 if len(self) else 0

    @classmethod
    def from_episodes(cls, files: Sequence[Episodes], history_length: int) -> TransitionSet:
        if not files:
            raise ValueError("no episode data to build transitions from")
        settings, parts = [], {k: [] for k in ("obs", "act", "next", "hist", "traj", "setting", "logf", "t")}
        trajectory_offset = 0
        for data in files:
            key = dict(data.setting)
            if key not in settings:
                settings.append(key)
            _, local_traj = np.unique(data.episode, return_inverse=True)
            parts["obs"].append(data.observations)
            parts["act"].append(data.actions)
            parts["next"].append(data.next_observations)
            parts["hist"].append(episode_histories(data.observations, data.actions, data.next_observations,
                                                   data.episode, history_length))
            parts["traj"].append(local_traj + trajectory_offset)
            parts["setting"].append(np.full(len(data.rewards), settings.index(key)))
            parts["logf"].append(np.tile(np.log(list(key.values())), (len(data.rewards), 1)))
            parts["t"].append(data.timestep)
            trajectory_offset += int(local_traj.max()) + 1
        cat = {k: np.concatenate(v) for k, v in parts.items()}
        f32 = lambda x: torch.as_tensor(x, dtype=torch.float32)  # noqa: E731
        return cls(
            observations=f32(cat["obs"]), actions=f32(cat["act"]), next_observations=f32(cat["next"]),
            histories=f32(cat["hist"]), trajectory=torch.as_tensor(cat["traj"], dtype=torch.long),
            setting_index=torch.as_tensor(cat["setting"], dtype=torch.long), log_factors=f32(cat["logf"]),
            timestep=torch.as_tensor(cat["t"], dtype=torch.long), settings=settings,
        )
