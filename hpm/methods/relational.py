"""What RIA and HPM share: the controlled direct effect between contexts, the similarity it
gives, the relational head, and the (adaptively weighted) relational loss of Eq. 3."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from hpm.models.networks import mlp


def direct_effect_distance(dynamics, obs: torch.Tensor, actions: torch.Tensor, contexts: torch.Tensor) -> torch.Tensor:
    """d_jk (M, M) = mean over the (s_i, a_i), ensemble members and state dims of
    |mu(s_i, a_i; c_j) - mu(s_i, a_i; c_k)|: the average controlled direct effect of swapping
    context c_k for c_j with the state and action held fixed (Eq. 2, appendix A.6).

    obs, actions: (N, .) one batch of (s, a); contexts: (M, context_dim). Means are the
    dynamics model's normalised-delta means, so every state dim counts on one scale.
    """
    m, n = len(contexts), len(obs)
    members = dynamics.ensemble_size
    rows_obs = obs[None].expand(m, n, obs.shape[-1]).reshape(1, m * n, -1).expand(members, -1, -1)
    rows_act = actions[None].expand(m, n, actions.shape[-1]).reshape(1, m * n, -1).expand(members, -1, -1)
    rows_z = contexts[:, None].expand(m, n, contexts.shape[-1]).reshape(1, m * n, -1).expand(members, -1, -1)
    mean, _ = dynamics(rows_obs, rows_act, rows_z)  # (E, M * N, obs_dim)
    effects = mean.reshape(members, m, n * mean.shape[-1]).permute(1, 0, 2).reshape(m, -1)
    return torch.cdist(effects, effects, p=1) / effects.shape[1]


def euclidean_distance(contexts: torch.Tensor) -> torch.Tensor:
    """The ablation's similarity measure (Figure 5): plain distance between the vectors."""
    return torch.cdist(contexts, contexts, p=2)


def similarity(distance: torch.Tensor, beta: float, over_all_pairs: bool = False) -> torch.Tensor:
    """w = exp(-d / beta), with d first divided by its standard deviation over the distinct
    pairs, so that one beta serves measures on different scales. Not trained through (a target
    weight, as in RIA). over_all_pairs: RIA's code's scale instead, the population std over the
    whole M x M matrix, the diagonal's zeros included, + 1e-6 (docs/upstream.md, "Models")."""
    distance = distance.detach()
    m = len(distance)
    if over_all_pairs:
        return torch.exp(-distance / (distance.std(correction=0) + 1e-6) / beta)
    if m > 1:
        off_diagonal = distance[~torch.eye(m, dtype=torch.bool, device=distance.device)]
        scale = off_diagonal.std() if m > 2 else off_diagonal.mean()
        distance = distance / scale.clamp_min(1e-8)
    return torch.exp(-distance / beta)


class RelationHead(nn.Module):
    """h([z, c]) -> the logit that (z, c) is a positive pair. `hidden` = []: RIA's linear head."""

    def __init__(self, context_dim: int, hidden: list[int]):
        super().__init__()
        self.net = mlp(2 * context_dim, list(hidden), 1, "relu")

    def forward(self, queries: torch.Tensor, keys: torch.Tensor) -> torch.Tensor:
        """Logits (Q, K) for every pair of queries (Q, d) and keys (K, d): net([z, c]).

        The first layer is applied to each side once, W [z, c] + b = (W_z z + b) + W_c c, and
        the two broadcast over the pairs, rather than to Q x K concatenated pairs (the same
        function with (Q + K) / (2 Q K) of that layer's multiply-adds)."""
        first, rest = self.net[0], self.net[1:]
        d = queries.shape[-1]
        hidden = (F.linear(queries, first.weight[:, :d], first.bias)[:, None]
                  + F.linear(keys, first.weight[:, d:])[None])  # (Q, K, first layer's width)
        return rest(hidden)[..., 0]


def relational_loss(logits: torch.Tensor, positive: torch.Tensor, weight: torch.Tensor,
                    include: torch.Tensor | None = None) -> torch.Tensor:
    """Eq. 3: -mean over pairs of [y + (1-y) w] log h + (1-y)(1-w) log(1-h).

    Since 1 - (y + (1-y) w) = (1-y)(1-w), this is binary cross-entropy against the soft target
    y + (1-y) w: w = 0 gives plain BCE with the labels y, and a similar negative (w near 1) is
    not pushed away. `include` masks the pairs that count (e.g. not z with itself).
    """
    positive = positive.to(logits.dtype)
    target = positive + (1 - positive) * weight.to(logits.dtype)
    losses = F.binary_cross_entropy_with_logits(logits, target, reduction="none")
    if include is None:
        return losses.mean()
    return losses[include].mean()


def relation_subset(batch_z: torch.Tensor, trajectory: torch.Tensor, limit: int) -> tuple[torch.Tensor, torch.Tensor]:
    """At most `limit` of the batch's z (E, S, d) with their trajectory labels, members first.
    The batch is a random draw already, so the leading rows are a random subset too."""
    z, labels = batch_z.flatten(0, 1), trajectory.flatten()
    return z[:limit], labels[:limit]


def intervention_inputs(batch, count: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """`count` transitions (s, a, s') spread evenly over the batch's steps: the inputs held
    fixed while the context is swapped (s' for a backward model). Deterministic given the
    batch, so a resumed run repeats it."""
    obs = batch.obs.flatten(0, 2)
    index = torch.linspace(0, len(obs) - 1, min(count, len(obs))).round().long()
    return obs[index], batch.actions.flatten(0, 2)[index], batch.next_obs.flatten(0, 2)[index]
