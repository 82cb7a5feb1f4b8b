"""The context-conditioned dynamics model: f(s, a, z) -> distribution of the normalised delta.

A probabilistic ensemble (Gaussian heads with learned soft log-variance bounds, docs/upstream.md "Models")
or a deterministic one, by config. Normalisation statistics are buffers of the model, refit
over all data at each fit, so a checkpoint carries them.
"""

from __future__ import annotations

import copy

import torch
import torch.nn.functional as F
from torch import nn

from hpm.models.networks import EnsembleMLP
from hpm.specs import DynamicsConfig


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


class DynamicsModel(nn.Module):
    """`heads` > 1 gives several prediction heads over one trunk (TMCL): then the last `heads`
    columns of the context are head weights (one-hot: pick a head) and the rest is the z fed
    to the trunk, so the planner and the evaluation pass one context tensor either way."""

    def __init__(self, obs_dim: int, act_dim: int, context_dim: int, config: DynamicsConfig, heads: int = 1):
        super().__init__()
        if heads > 1 and context_dim < heads:
            raise ValueError(f"a {heads}-head model needs the context's last {heads} columns as head weights")
        self.obs_dim, self.act_dim, self.context_dim, self.config = obs_dim, act_dim, context_dim, config
        self.heads = heads
        self.out_per_head = 2 * obs_dim if config.probabilistic else obs_dim
        trunk_context = context_dim - heads if heads > 1 else context_dim
        self.net = EnsembleMLP(config.ensemble_size, obs_dim + act_dim + trunk_context, self.out_per_head * heads,
                               config.hidden, config.layers, config.activation)
        self.obs_normalizer = Normalizer(obs_dim)
        self.delta_normalizer = Normalizer(obs_dim)
        if config.probabilistic:
            self.max_logvar = nn.Parameter(torch.full((obs_dim,), config.max_logvar_init))
            self.min_logvar = nn.Parameter(torch.full((obs_dim,), config.min_logvar_init))

    @property
    def ensemble_size(self) -> int:
        return self.config.ensemble_size

    def for_planning(self, dtype: torch.dtype) -> DynamicsModel:
        """This model for the planner in `dtype`: itself for float32, else a frozen copy whose
        MLP weights are cast once (not per call). Only the MLP runs in `dtype`: inputs are
        normalised in float32 and cast, outputs cast back, so the log-variance bounds, the
        sampling, the states and the rewards stay float32."""
        if dtype == torch.float32:
            return self
        planning = copy.deepcopy(self).eval().requires_grad_(False)
        planning.net.to(dtype)
        return planning

    def _net(self, x: torch.Tensor) -> torch.Tensor:
        dtype = self.net.layers[0].weight.dtype
        return self.net(x) if x.dtype == dtype else self.net(x.to(dtype)).to(x.dtype)

    def fit_normalizers(self, observations: torch.Tensor, next_observations: torch.Tensor) -> None:
        self.obs_normalizer.fit(observations)
        self.delta_normalizer.fit(next_observations - observations)

    def _heads_output(self, out: torch.Tensor):
        if not self.config.probabilistic:
            return out, None
        mean, logvar = out.split(self.obs_dim, dim=-1)
        logvar = self.max_logvar - F.softplus(self.max_logvar - logvar)
        logvar = self.min_logvar + F.softplus(logvar - self.min_logvar)
        return mean, logvar

    def head_outputs(self, obs: torch.Tensor, action: torch.Tensor, z: torch.Tensor):
        """Every head's mean and log-variance (E, B, heads, obs_dim), from the trunk's z (no head weights)."""
        out = self._net(torch.cat([self.obs_normalizer.normalize(obs), action, z], dim=-1))
        return self._heads_output(out.unflatten(-1, (self.heads, self.out_per_head)))

    def forward(self, obs: torch.Tensor, action: torch.Tensor, context: torch.Tensor):
        """Inputs (E, B, .) -> normalised-delta mean (E, B, obs_dim) and log-variance (or None)."""
        if self.heads > 1:
            z, head_weights = context.split([self.context_dim - self.heads, self.heads], dim=-1)
            mean, logvar = self.head_outputs(obs, action, z)
            mean = (mean * head_weights[..., None]).sum(-2)
            return mean, None if logvar is None else (logvar * head_weights[..., None]).sum(-2)
        x = torch.cat([self.obs_normalizer.normalize(obs), action, context], dim=-1)
        return self._heads_output(self._net(x))

    def normalized_target(self, obs: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        return self.delta_normalizer.normalize(next_obs - obs)

    def sample_losses(self, mean, logvar, target) -> torch.Tensor:
        """Per-sample prediction loss (mean over state dims), without the bound penalty:
        the Gaussian NLL up to constants, or the squared error (Eq. 4)."""
        if logvar is None:
            return ((mean - target) ** 2).mean(-1)
        return ((mean - target) ** 2 * torch.exp(-logvar) + logvar).mean(-1)

    def bound_penalty(self) -> torch.Tensor:
        """The soft log-variance bounds' penalty, shared by the members (0 for a deterministic model)."""
        if not self.config.probabilistic:
            return torch.zeros(())
        return self.config.logvar_bound_weight * (self.max_logvar.sum() - self.min_logvar.sum())

    def loss(self, obs, action, context, next_obs, bound: bool = True) -> torch.Tensor:
        """Per-member prediction loss (E,): Gaussian NLL with the bound penalty (unless `bound`
        is False: a second loss on the same model counts it once), or MSE (Eq. 4)."""
        mean, logvar = self(obs, action, context)
        per_sample = self.sample_losses(mean, logvar, self.normalized_target(obs, next_obs)).flatten(1).mean(1)
        return per_sample + self.bound_penalty() / self.ensemble_size if bound else per_sample

    def predict_next(self, obs, action, context, noise: torch.Tensor | None = None) -> torch.Tensor:
        """Next observations (E, B, obs_dim): the mean, or a sample when standard-normal `noise`
        (E, B, obs_dim) is given and the model is probabilistic."""
        mean, logvar = self(obs, action, context)
        if logvar is not None and noise is not None:
            mean = mean + torch.exp(0.5 * logvar) * noise
        return obs + self.delta_normalizer.denormalize(mean)
