"""A learned world model: the dynamics model with the method that supplies its context, and
its model file (save_world, load_world). It sits above hpm.methods and hpm.models, which it
joins; neither imports it."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import torch
from torch import nn

from hpm.io import cpu_state, load_torch, save_torch
from hpm.methods import Dims, Method, build_method
from hpm.models.dynamics import DynamicsModel
from hpm.specs import DynamicsConfig, TrainConfig


class ModelFileError(RuntimeError):
    """A model file that cannot be read, or that another training config wrote."""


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
        and true log factors (N, n_params): (N, context_dim), or (N, E, context_dim) where each
        ensemble member has its own (T-MCL's per-member head)."""
        return self.method.online_context(self, obs, histories, log_factors)

    @torch.no_grad()
    def embedding(self, obs: torch.Tensor, histories: torch.Tensor, log_factors: torch.Tensor) -> torch.Tensor:
        """The learned z (N, z_dim) that the clustering stage scores."""
        return self.method.embedding(self, obs, histories, log_factors)


def save_world(world: WorldModel, config: TrainConfig, path: Path) -> None:
    save_torch({"config": dataclasses.asdict(config), "dims": dataclasses.asdict(world.dims),
                "state_dict": cpu_state(world.state_dict())}, path)


def load_world(path: str | Path, fingerprint: str | None = None) -> tuple[WorldModel, TrainConfig]:
    """The model in `path` and its training config, on the CPU; with `fingerprint`, refuse a
    model that another training config wrote (a stale or copied file)."""
    path = Path(path)
    try:
        saved = load_torch(path)
        config = TrainConfig.from_dict(saved["config"])
        world = WorldModel(Dims(**saved["dims"]), config.method_kind, config.method_options, config.dynamics)
        world.load_state_dict(saved["state_dict"])
    except Exception as error:  # any failure to read a model is the file's fault: say which
        raise ModelFileError(f"model file {path} is unreadable or incompatible ({error})") from error
    if fingerprint is not None and config.fingerprint() != fingerprint:
        raise ModelFileError(f"model file {path} was trained with another config (fingerprint {config.fingerprint()}, "
                            f"this config's is {fingerprint}); rerun its train job, e.g. snakemake --forcerun train")
    return world.eval(), config
