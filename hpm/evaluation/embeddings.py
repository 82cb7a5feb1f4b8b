"""The learned z on held-out episodes, for the clustering stage (the paper's Table 3 and PCA figures).

z is taken every `stride` steps once the history is full (step >= K), from the episodes of
the collect stage's heldout (training settings) and test splits, which no model trained on.
"""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd
import torch

from hpm.data.episodes import Episodes
from hpm.data.transitions import TransitionSet
from hpm.settings import setting_id


@torch.no_grad()
def split_embeddings(world, files: Sequence[Episodes], history_length: int, stride: int) -> pd.DataFrame:
    """One row per sampled step: setting, trajectory (unique within the split), timestep, z0.."""
    ts = TransitionSet.from_episodes(list(files), history_length)
    keep = (ts.timestep >= history_length) & ((ts.timestep - history_length) % stride == 0)
    if not keep.any():
        raise ValueError(f"no step has a full history of {history_length} pairs: episodes are too short to embed")
    z = world.embedding(ts.observations[keep], ts.histories[keep], ts.log_factors[keep])
    table = pd.DataFrame(z.numpy(), columns=[f"z{i}" for i in range(z.shape[1])])
    table.insert(0, "setting", [setting_id(ts.settings[i]) for i in ts.setting_index[keep].tolist()])
    table.insert(1, "trajectory", ts.trajectory[keep].numpy())
    table.insert(2, "timestep", ts.timestep[keep].numpy())
    return table


def evaluate_embeddings(env_name: str, method: str, seed: int, world, splits: dict[str, Sequence[Episodes]],
                        history_length: int, stride: int) -> pd.DataFrame:
    parts = []
    for split, files in splits.items():
        table = split_embeddings(world, files, history_length, stride)
        for position, (key, value) in enumerate({"env": env_name, "method": method, "seed": seed,
                                                 "split": split}.items()):
            table.insert(position, key, value)
        parts.append(table)
    return pd.concat(parts, ignore_index=True)
