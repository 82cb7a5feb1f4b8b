"""What every method is: a way to produce the context z, and the losses that train it.

A method is an nn.Module that owns its context machinery (an encoder, prototypes, heads).
The shared dynamics model, training loop, planner and evaluation see only this interface:

    context_dim                    size of z (0: no context)
    context(histories, log_factors) -> z   (..., context_dim) from normalised histories
    loss(dynamics, batch) -> {"total": ..., <named terms>: ...}
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import torch
from torch import nn


@dataclass(frozen=True)
class Dims:
    obs_dim: int
    act_dim: int
    n_params: int
    history_length: int


@dataclass
class Batch:
    """A minibatch per ensemble member: every tensor is (E, B, ...)."""

    obs: torch.Tensor
    actions: torch.Tensor
    next_obs: torch.Tensor
    histories: torch.Tensor  # normalised
    log_factors: torch.Tensor
    trajectory: torch.Tensor


class Method(nn.Module):
    kind: ClassVar[str]
    learns_model: ClassVar[bool] = True

    def __init__(self, dims: Dims, options: dict[str, Any]):
        super().__init__()
        self.dims = dims

    @property
    def context_dim(self) -> int:
        raise NotImplementedError

    def context(self, histories: torch.Tensor, log_factors: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def prediction_loss(self, dynamics, batch: Batch, z: torch.Tensor) -> torch.Tensor:
        return dynamics.loss(batch.obs, batch.actions, z, batch.next_obs).sum()

    def loss(self, dynamics, batch: Batch) -> dict[str, torch.Tensor]:
        """Default: the prediction loss alone (Eq. 4), through z into the context machinery."""
        prediction = self.prediction_loss(dynamics, batch, self.context(batch.histories, batch.log_factors))
        return {"total": prediction, "prediction": prediction}
