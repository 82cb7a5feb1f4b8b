"""Prediction error of a learned model on held-out data: one-step and open-loop multi-step.

From every start t of every held-out episode, the model rolls forward h steps on the
recorded actions (ensemble mean of the members' mean predictions; z from the history at t,
fixed over the rollout) and is compared with the recorded s_{t+h}.

`mse_normalized` divides each observation dimension's error by one scale per env: the std of
the held-out episodes of the training settings (random actions, the same files for every method
and seed). A model's own normaliser would not do: it is fitted on that run's data, MPC episodes
included, so it differs by method and seed (by a factor of 1.6 in pendulum's first dimension
over the table3 runs) and would rank methods by the data they collected.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import torch

from hpm.data.episodes import Episodes
from hpm.data.transitions import TransitionSet
from hpm.models.dynamics import Normalizer
from hpm.settings import setting_id


def observation_scale(files: Sequence[Episodes]) -> torch.Tensor:
    """Per-dimension std of the observations of `files`, the scale of mse_normalized, as the
    model's normaliser computes one (a constant dimension gets 1)."""
    if not files:
        raise ValueError("the scale of the prediction error needs held-out episodes; none were given")
    observations = torch.as_tensor(np.concatenate([f.observations for f in files]), dtype=torch.float32)
    normalizer = Normalizer(observations.shape[1])
    normalizer.fit(observations)
    return normalizer.std


@torch.no_grad()
def prediction_errors(world, files: Sequence[Episodes], horizons: Sequence[int], history_length: int,
                      scale: torch.Tensor) -> list[dict]:
    """Rows per file (setting) and horizon; `scale` (observation_scale) divides the errors of
    mse_normalized."""
    rows = []
    members = world.dynamics.ensemble_size

    def expand(x):  # the same inputs to every ensemble member
        return x[None].expand(members, *x.shape)

    for data in files:
        ts = TransitionSet.from_episodes([data], history_length)
        z = world.online_context(ts.observations, ts.histories, ts.log_factors)
        contexts = expand(z) if z.dim() == 2 else z.transpose(0, 1)  # (N, E, d): one per member
        state = ts.observations
        errors = {}
        for h in range(1, max(horizons) + 1):
            # valid starts: the h-th step after t is still in t's episode
            index = torch.arange(len(ts)) + (h - 1)
            valid = index < len(ts)
            index = index.clamp(max=len(ts) - 1)
            valid &= ts.trajectory[index] == ts.trajectory
            state = world.dynamics.predict_next(expand(state), expand(ts.actions[index]), contexts).mean(0)
            if h in horizons:
                error = (state - ts.next_observations[index])[valid]
                errors[h] = (float((error**2).mean()), float(((error / scale) ** 2).mean()), int(valid.sum()))
        for h in horizons:
            mse, mse_normalized, count = errors[h]
            rows.append({"setting": setting_id(data.setting), "horizon": h, "mse": mse,
                         "mse_normalized": mse_normalized, "starts": count})
    return rows


def evaluate_prediction(env_name: str, method: str, seed: int, world, splits: dict[str, Sequence[Episodes]],
                        horizons: Sequence[int], history_length: int) -> pd.DataFrame:
    """One row per (split, setting, horizon); both splits' errors in the scale of the training
    settings' held-out episodes (split `heldout`)."""
    if "heldout" not in splits:
        raise ValueError(f"prediction errors need the training settings' held-out episodes (split 'heldout') "
                         f"for their scale; got splits {sorted(splits)}")
    scale = observation_scale(splits["heldout"])
    rows = []
    for split, files in splits.items():
        for row in prediction_errors(world, files, horizons, history_length, scale):
            rows.append({"env": env_name, "method": method, "seed": seed, "split": split, **row})
    return pd.DataFrame(rows)
