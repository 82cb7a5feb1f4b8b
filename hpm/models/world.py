"""A learned world model: the dynamics model with the method that supplies its context."""

from __future__ import annotations

import torch
from torch import nn

from hpm.methods import Dims, Method, build_method
from hpm.models.dynamics import DynamicsModel
from hpm.specs import DynamicsConfig


class WorldModel(nn.Module):
    def __init__(self, dims: Dims, method_kind: str, method_options: dict, dynamics_config: DynamicsConfig):
        super().__init__()
        self.dims = dims
        self.method: Method = build_method(method_kind, dims, method_options, dynamics_config)
        self.dynamics = DynamicsModel(dims.obs_dim, dims.act_dim, self.method.context_dim, dynamics_config,
                                      heads=self.method.prediction_heads)

    def normalize_history(self, histories: torch.Tensor) -> torch.Tensor:
        """(..., K, obs_dim + act_dim) raw (delta s, a) pairs -> the encoder's input scale."""
        deltas, actions = histories.split([self.dims.obs_dim, self.dims.act_dim], dim=-1)
        return torch.cat([self.dynamics.delta_normalizer.normalize(deltas), actions], dim=-1)

    @torch.no_grad()
    def online_context(self, obs: torch.Tensor, histories: torch.Tensor, log_factors: torch.Tensor) -> torch.Tensor:
        """The planner's context from current observations (N, obs_dim), raw histories (N, K, d)
        and true log factors (N, n_params)."""
        return self.method.online_context(self, obs, histories, log_factors)

    @torch.no_grad()
    def embedding(self, obs: torch.Tensor, histories: torch.Tensor, log_factors: torch.Tensor) -> torch.Tensor:
        """The learned z (N, z_dim) that the clustering stage scores."""
        return self.method.embedding(self, obs, histories, log_factors)
