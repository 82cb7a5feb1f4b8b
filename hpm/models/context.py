"""The context encoder g(tau_{t-K:t-1}) -> z over the last K (delta s, a) pairs."""

from __future__ import annotations

import torch
from torch import nn

from hpm.models.networks import mlp


class ContextEncoder(nn.Module):
    def __init__(self, history_length: int, pair_dim: int, context_dim: int, hidden: tuple[int, ...],
                 activation_name: str = "relu"):
        # hidden: the method's encoder_hidden option (its default: hpm.catalog)
        super().__init__()
        self.net = mlp(history_length * pair_dim, list(hidden), context_dim, activation_name)
        self.context_dim = context_dim

    @classmethod
    def for_dims(cls, dims, options) -> ContextEncoder:
        """The encoder a method's options ask for (context_dim, encoder_hidden)."""
        return cls(dims.history_length, dims.obs_dim + dims.act_dim, int(options["context_dim"]),
                   tuple(options["encoder_hidden"]))

    def forward(self, histories: torch.Tensor) -> torch.Tensor:
        """(..., K, pair_dim) normalised histories -> (..., context_dim)."""
        return self.net(histories.flatten(-2))
