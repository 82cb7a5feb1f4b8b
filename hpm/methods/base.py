"""What every method is: a way to produce the context z, and the losses that train it.

A method is an nn.Module that owns its context machinery (an encoder, prototypes, heads).
The shared dynamics model, training loop, planner and evaluation see only this interface:

    context_dim                         size of the context the dynamics model takes (0: none)
    context(histories, log_factors)     z (..., context_dim) from normalised histories
    loss(dynamics, batch)               {"total": ..., <named terms>: ...}
    online_context(world, obs, raw_histories, log_factors)
                                        the context the planner uses (default: context())
    embedding(world, obs, raw_histories, log_factors)
                                        the z that is clustered (default: online_context())
    prepare_fit(iteration, data)        called before each fit (normalisers, schedules)

Options come from the config's method table; hpm.catalog declares every option a kind takes (its
`defaults` here) and its traits, so the workflow can read them without torch.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import torch
from torch import nn

from hpm import catalog
from hpm.config import check_method_options
from hpm.models.context import ContextEncoder


@dataclass(frozen=True)
class Dims:
    obs_dim: int
    act_dim: int
    n_params: int
    history_length: int
    num_trajectories: int = 0  # trajectories a training run will have in all (HPM's prototypes)


@dataclass
class Batch:
    """Segments per ensemble member: S segments of F consecutive steps of one trajectory.

    obs, actions, next_obs: (E, S, F, .); histories (normalised) and log_factors at each
    segment's first step: (E, S, K, .) and (E, S, n_params); trajectory: (E, S). One z per
    segment serves its F steps, as in the baselines.
    """

    obs: torch.Tensor
    actions: torch.Tensor
    next_obs: torch.Tensor
    histories: torch.Tensor
    log_factors: torch.Tensor
    trajectory: torch.Tensor

    @property
    def segment_length(self) -> int:
        return self.obs.shape[2]

    def steps(self, x: torch.Tensor) -> torch.Tensor:
        """(E, S, F, d) -> (E, S * F, d)."""
        return x.flatten(1, 2)

    def per_step(self, z: torch.Tensor) -> torch.Tensor:
        """A per-segment tensor (E, S, d) repeated over the segment's steps: (E, S * F, d)."""
        return z[:, :, None].expand(-1, -1, self.segment_length, -1).flatten(1, 2)


# kind -> class: every Method subclass that declares a `kind` registers itself here when its
# module is imported (hpm.methods imports every module of the package).
METHOD_CLASSES: dict[str, type[Method]] = {}


class Method(nn.Module):
    kind: ClassVar[str]
    # bound from hpm.catalog by `kind` when a subclass declares one
    has_embedding: ClassVar[bool]  # a z worth clustering
    defaults: ClassVar[Mapping[str, Any]] = {}
    # True: the constructor also takes the forward dynamics model's DynamicsConfig (CaDM's backward model)
    builds_like_dynamics: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "kind" in cls.__dict__:
            overridden = [name for name in ("has_embedding", "defaults") if name in cls.__dict__]
            if overridden:
                raise TypeError(f"{cls.__name__}: {', '.join(overridden)} come from hpm.catalog, not the class body")
            declared = catalog.method_kind(cls.kind)
            if not declared.learns_model:
                raise TypeError(f"{cls.__name__}: kind {cls.kind!r} plans in the {declared.planner}; it has no class")
            if cls.kind in METHOD_CLASSES:
                raise TypeError(f"{cls.__name__}: kind {cls.kind!r} is already {METHOD_CLASSES[cls.kind].__name__}'s")
            cls.has_embedding = declared.has_embedding
            cls.defaults = declared.options
            METHOD_CLASSES[cls.kind] = cls

    def __init__(self, dims: Dims, options: dict[str, Any]):
        super().__init__()
        check_method_options(self.kind, options)  # the config schema's check: one statement of each option
        self.dims = dims
        self.options = {**self.defaults, **options}

    @property
    def context_dim(self) -> int:
        raise NotImplementedError

    @property
    def prediction_heads(self) -> int:
        return 1

    def context(self, histories: torch.Tensor, log_factors: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def online_context(self, world, obs: torch.Tensor, raw_histories: torch.Tensor,
                       log_factors: torch.Tensor) -> torch.Tensor:
        return self.context(world.normalize_history(raw_histories), log_factors)

    def embedding(self, world, obs, raw_histories, log_factors) -> torch.Tensor:
        return self.online_context(world, obs, raw_histories, log_factors)

    def prepare_fit(self, iteration: int, data) -> None:
        pass

    def prediction_loss(self, dynamics, batch: Batch, z: torch.Tensor, bound: bool = True) -> torch.Tensor:
        """Eq. 4 summed over members, with one z (E, S, d) per segment."""
        return dynamics.loss(batch.steps(batch.obs), batch.steps(batch.actions), batch.per_step(z),
                             batch.steps(batch.next_obs), bound=bound).sum()

    def loss(self, dynamics, batch: Batch) -> dict[str, torch.Tensor]:
        """Default: the prediction loss alone (Eq. 4), through z into the context machinery."""
        prediction = self.prediction_loss(dynamics, batch, self.context(batch.histories, batch.log_factors))
        return {"total": prediction, "prediction": prediction}


class EncoderMethod(Method):
    """A method whose z comes from a context encoder over the history (options context_dim,
    encoder_hidden; docs/upstream.md, "Models": 256-128-64 ReLU -> 10)."""

    def __init__(self, dims: Dims, options: dict[str, Any]):
        super().__init__(dims, options)
        self.encoder = ContextEncoder.for_dims(dims, self.options)

    @property
    def context_dim(self) -> int:
        return self.encoder.context_dim

    def context(self, histories, log_factors):
        return self.encoder(histories)
