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


def optimize(objective: Objective, mean: torch.Tensor, config: CEMConfig,
             generators: Sequence[torch.Generator], lower: float = -1.0, upper: float = 1.0) -> torch.Tensor:
    """The optimised mean action sequences (N, H, A), from initial means (N, H, A)."""
    n = mean.shape[0]
    if len(generators) != n:
        raise ValueError(f"one generator per problem: {len(generators)} for {n}")
    var = torch.full_like(mean, config.init_var)
    # drawn on the CPU from each problem's generator: the same samples on any device
    noise = torch.empty((n, config.population) + mean.shape[1:], dtype=mean.dtype)
    for _ in range(config.iterations):
        capped_var = torch.minimum(var, torch.minimum((mean - lower) / 2, (upper - mean) / 2) ** 2)
        for i, generator in enumerate(generators):
            torch.nn.init.trunc_normal_(noise[i], 0.0, 1.0, -2.0, 2.0, generator=generator)
        samples = mean[:, None] + capped_var.sqrt()[:, None] * noise.to(mean.device)
        values = objective(samples)
        values = torch.where(torch.isnan(values), torch.full_like(values, -torch.inf), values)
        elite_index = values.topk(config.elites, dim=1).indices
        elites = samples.gather(1, elite_index[:, :, None, None].expand((-1, -1) + mean.shape[1:]))
        mean = config.alpha * mean + (1 - config.alpha) * elites.mean(1)
        var = config.alpha * var + (1 - config.alpha) * elites.var(1, unbiased=False)
    return mean
