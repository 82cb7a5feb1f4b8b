"""Building blocks: an ensemble of MLPs evaluated as one batched matmul per layer."""

from __future__ import annotations

import math

import torch
from torch import nn

ACTIVATIONS = {"swish": nn.SiLU, "relu": nn.ReLU, "tanh": nn.Tanh}


def activation(name: str) -> nn.Module:
    try:
        return ACTIVATIONS[name]()
    except KeyError:
        raise ValueError(f"unknown activation {name!r}; expected one of {', '.join(ACTIVATIONS)}") from None


class EnsembleLinear(nn.Module):
    """E independent linear layers: (E, B, in) -> (E, B, out) in one baddbmm."""

    def __init__(self, ensemble_size: int, in_features: int, out_features: int):
        super().__init__()
        self.weight = nn.Parameter(torch.empty(ensemble_size, in_features, out_features))
        self.bias = nn.Parameter(torch.zeros(ensemble_size, 1, out_features))
        bound = 1.0 / math.sqrt(in_features)  # torch.nn.Linear's default init, per member
        nn.init.uniform_(self.weight, -bound, bound)
        nn.init.uniform_(self.bias, -bound, bound)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.baddbmm(self.bias, x, self.weight)


def layer_stack(linear, in_features: int, hidden: list[int], out_features: int, activation_name: str) -> nn.Sequential:
    """linear(in, out) layers with an activation between them (none after the last)."""
    sizes = [in_features] + list(hidden)
    blocks: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        blocks += [linear(a, b), activation(activation_name)]
    blocks.append(linear(sizes[-1], out_features))
    return nn.Sequential(*blocks)


class EnsembleMLP(nn.Module):
    def __init__(self, ensemble_size: int, in_features: int, out_features: int, hidden: int, layers: int,
                 activation_name: str):
        super().__init__()
        self.net = layer_stack(lambda a, b: EnsembleLinear(ensemble_size, a, b), in_features, [hidden] * layers,
                               out_features, activation_name)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


def mlp(in_features: int, hidden: list[int], out_features: int, activation_name: str) -> nn.Sequential:
    return layer_stack(nn.Linear, in_features, hidden, out_features, activation_name)
