"""The cross-entropy method over action sequences, for many problems at once.

`optimize` improves one Gaussian per problem (N of them) over (horizon x act_dim) action
sequences: sample a population from a truncated normal whose variance is capped by the
distance to the bounds, keep the elites, smooth the mean and variance (docs/upstream.md, "Planning").
Each problem draws from its own generator, so problem i gets the same samples whether it
is optimised alone or with others.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch

from hpm.specs import CEMConfig

Objective = Callable[[torch.Tensor], torch.Tensor]  # (N, P, H, A) -> (N, P) values to maximise


def truncated_noise(n: int, population: int, shape: tuple[int, ...], generators: Sequence[torch.Generator],
                    dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """Standard-normal noise truncated to [-2, 2], (n, population, *shape), problem i's from generators[i]
    (drawn on the CPU: the same samples on any device)."""
    noise = torch.empty((n, population) + tuple(shape), dtype=dtype)
    for i, generator in enumerate(generators):
        torch.nn.init.trunc_normal_(noise[i], 0.0, 1.0, -2.0, 2.0, generator=generator)
    return noise


def capped_variance(mean: torch.Tensor, var: torch.Tensor, lower: float, upper: float) -> torch.Tensor:
    """The variance capped by the distance to the bounds, so that 2-std samples stay within them (PETS)."""
    return torch.minimum(var, torch.minimum((mean - lower) / 2, (upper - mean) / 2) ** 2)


def optimize(objective: Objective, mean: torch.Tensor, config: CEMConfig,
             generators: Sequence[torch.Generator], lower: float = -1.0, upper: float = 1.0) -> torch.Tensor:
    """The optimised mean action sequences (N, H, A), from initial means (N, H, A)."""
    n = mean.shape[0]
    if len(generators) != n:
        raise ValueError(f"one generator per problem: {len(generators)} for {n}")
    var = torch.full_like(mean, config.init_var)
    for _ in range(config.iterations):
        noise = truncated_noise(n, config.population, mean.shape[1:], generators, mean.dtype).to(mean.device)
        samples = mean[:, None] + capped_variance(mean, var, lower, upper).sqrt()[:, None] * noise
        _, _, mean, var = update(samples, objective(samples), mean, var, config)
    return mean


def update(samples: torch.Tensor, values: torch.Tensor, mean: torch.Tensor, var: torch.Tensor,
           config: CEMConfig) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """One CEM update from samples (N, P, H, A) and their values (N, P; NaN and +-inf rank
    last: a diverged model's +inf is no plan): the elites' values (N, K) and the elites
    (N, K, H, A), best first, and the smoothed mean and variance (CEM's and iCEM's)."""
    values = torch.where(torch.isfinite(values), values, torch.full_like(values, -torch.inf))
    elite_values, elite_index = values.topk(config.elites, dim=1)
    elites = samples.gather(1, elite_index[:, :, None, None].expand((-1, -1) + mean.shape[1:]))
    mean = config.alpha * mean + (1 - config.alpha) * elites.mean(1)
    var = config.alpha * var + (1 - config.alpha) * elites.var(1, unbiased=False)
    return elite_values, elites, mean, var


def shift(sequences: torch.Tensor) -> torch.Tensor:
    """Sequences (..., H, A) one step on: the first action dropped, 0 appended (the warm start)."""
    return torch.cat([sequences[..., 1:, :], torch.zeros_like(sequences[..., :1, :])], dim=-2)
