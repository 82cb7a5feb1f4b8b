"""A learned world model: the dynamics model with the method that supplies its context."""

from __future__ import annotations

import torch
from torch import nn

from hpm.methods import Dims, Method, build_method
from hpm.models.dynamics import DynamicsConfig, DynamicsModel


class WorldModel(nn.Module):
    def __init__(self, dims: Dims, method_kind: str, method_options: dict, dynamics_config: DynamicsConfig):
        super().__init__()
        self.dims = dims
        self.method: Method = build_method(method_kind, dims, method_options)
        self.dynamics = DynamicsModel(dims.obs_dim, dims.act_dim, self.method.context_dim, dynamics_config)

    def normalize_history(self, histories: torch.Tensor) -> torch.Tensor:
        """(..., K, obs_dim + act_dim) raw (delta s, a) pairs -> the encoder's input scale."""
        deltas, actions = histories.split([self.dims.obs_dim, self.dims.act_dim], dim=-1)
        return torch.cat([self.dynamics.delta_normalizer.normalize(deltas), actions], dim=-1)

    @torch.no_grad()
    def online_context(self, histories: torch.Tensor, log_factors: torch.Tensor) -> torch.Tensor:
        """z for the planner, from raw histories (N, K, d) and true log factors (N, n_params)."""
        return self.method.context(self.normalize_history(histories), log_factors)
