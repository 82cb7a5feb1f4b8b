"""The context-conditioned dynamics model: f(s, a, z) -> distribution of the normalised delta.

A probabilistic ensemble (Gaussian heads with learned soft log-variance bounds, baselines.md)
or a deterministic one, by config. Normalisation statistics are buffers of the model, refit
over all data at each fit, so a checkpoint carries them.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from hpm.models.networks import EnsembleMLP


class Normalizer(nn.Module):
    def __init__(self, dim: int):
        super().__init__()
        self.register_buffer("mean", torch.zeros(dim))
        self.register_buffer("std", torch.ones(dim))

    def fit(self, x: torch.Tensor) -> None:
        self.mean.copy_(x.mean(0))
        std = x.std(0)
        self.std.copy_(torch.where(std < 1e-6, torch.ones_like(std), std))  # constant dims pass through

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std

    def denormalize(self, x: torch.Tensor) -> torch.Tensor:
        return x * self.std + self.mean


@dataclass(frozen=True)
class DynamicsConfig:
    hidden: int = 200
    layers: int = 4
    ensemble_size: int = 5
    probabilistic: bool = True
    activation: str = "swish"
    max_logvar_init: float = 0.5
    min_logvar_init: float = -10.0
    logvar_bound_weight: float = 0.01


class DynamicsModel(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int, context_dim: int, config: DynamicsConfig):
        super().__init__()
        self.obs_dim, self.act_dim, self.context_dim, self.config = obs_dim, act_dim, context_dim, config
        out = 2 * obs_dim if config.probabilistic else obs_dim
        self.net = EnsembleMLP(config.ensemble_size, obs_dim + act_dim + context_dim, out, config.hidden,
                               config.layers, config.activation)
        self.obs_normalizer = Normalizer(obs_dim)
        self.delta_normalizer = Normalizer(obs_dim)
        if config.probabilistic:
            self.max_logvar = nn.Parameter(torch.full((obs_dim,), config.max_logvar_init))
            self.min_logvar = nn.Parameter(torch.full((obs_dim,), config.min_logvar_init))

    @property
    def ensemble_size(self) -> int:
        return self.config.ensemble_size

    def fit_normalizers(self, observations: torch.Tensor, next_observations: torch.Tensor) -> None:
        self.obs_normalizer.fit(observations)
        self.delta_normalizer.fit(next_observations - observations)

    def forward(self, obs: torch.Tensor, action: torch.Tensor, context: torch.Tensor):
        """Inputs (E, B, .) -> normalised-delta mean (E, B, obs_dim) and log-variance (or None)."""
        x = torch.cat([self.obs_normalizer.normalize(obs), action, context], dim=-1)
        out = self.net(x)
        if not self.config.probabilistic:
            return out, None
        mean, logvar = out.split(self.obs_dim, dim=-1)
        logvar = self.max_logvar - F.softplus(self.max_logvar - logvar)
        logvar = self.min_logvar + F.softplus(logvar - self.min_logvar)
        return mean, logvar

    def loss(self, obs, action, context, next_obs) -> torch.Tensor:
        """Per-member prediction loss (E,): Gaussian NLL with bound penalty, or MSE (Eq. 4)."""
        target = self.delta_normalizer.normalize(next_obs - obs)
        mean, logvar = self(obs, action, context)
        if logvar is None:
            return ((mean - target) ** 2).mean(dim=(1, 2))
        nll = ((mean - target) ** 2 * torch.exp(-logvar) + logvar).mean(dim=(1, 2))
        bound = self.config.logvar_bound_weight * (self.max_logvar.sum() - self.min_logvar.sum())
        return nll + bound / self.ensemble_size

    def predict_next(self, obs, action, context, noise: torch.Tensor | None = None) -> torch.Tensor:
        """Next observations (E, B, obs_dim): the mean, or a sample when standard-normal `noise`
        (E, B, obs_dim) is given and the model is probabilistic."""
        mean, logvar = self(obs, action, context)
        if logvar is not None and noise is not None:
            mean = mean + torch.exp(0.5 * logvar) * noise
        return obs + self.delta_normalizer.denormalize(mean)
