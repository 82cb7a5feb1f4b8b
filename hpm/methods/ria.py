"""RIA (Guo et al., 2021; docs/upstream.md, "Models"; our choices: docs/methods.md):
relational intervention among the z of a batch.

RIA keeps CaDM's backward model (its code is forked from CaDM's): the prediction loss is
forward + 0.5 backward. For pairs of z, the distance d is the direct effect of swapping one
for the other over the batch's transitions, in the forward model plus 0.5 x in the backward
one; the intervention loss pulls z of the same trajectory together in that sense, and the
relational loss, weighted by the intervention similarity w = exp(-(d / std d) / tau),
classifies same-trajectory pairs.
"""

from __future__ import annotations

import torch

from hpm.methods.base import Batch
from hpm.methods.cadm import CaDM
from hpm.methods.relational import (
    RelationHead,
    direct_effect_distance,
    intervention_inputs,
    relation_subset,
    relational_loss,
    similarity,
)
from hpm.specs import DynamicsConfig


class RIA(CaDM):
    kind = "ria"

    def __init__(self, dims, options, dynamics_config: DynamicsConfig):
        super().__init__(dims, options, dynamics_config)
        self.relation_head = RelationHead(self.context_dim, self.options["relation_hidden"])

    def loss(self, dynamics, batch: Batch) -> dict[str, torch.Tensor]:
        z = self.context(batch.histories, batch.log_factors)
        terms = self.prediction_terms(dynamics, batch, z)
        queries, labels = relation_subset(z, batch.trajectory, self.options["relation_samples"])
        same_trajectory = labels[:, None] == labels[None]
        obs, actions, next_obs = intervention_inputs(batch, self.options["intervention_samples"])
        forward = direct_effect_distance(dynamics, obs, actions, queries)
        backward = direct_effect_distance(self.backward_model, next_obs, actions, queries)
        distance = forward + self.options["backward_weight"] * backward
        if self.options["pairwise_terms"] == "upstream":
            intervention, relation = self.upstream_pairwise_terms(dynamics.ensemble_size, distance, forward, backward,
                                                                  queries, same_trajectory)
        else:
            not_self = ~torch.eye(len(labels), dtype=torch.bool, device=labels.device)
            pulled = same_trajectory & not_self
            intervention = distance[pulled].mean() if pulled.any() else distance.sum() * 0
            weights = similarity(distance, self.options["tau"])
            relation = relational_loss(self.relation_head(queries, queries), same_trajectory, weights, not_self)
        total = (terms["total"] + self.options["relation_weight"] * relation
                 + self.options["intervention_weight"] * intervention)
        return {**terms, "total": total, "relation": relation, "intervention": intervention}

    def upstream_pairwise_terms(self, members: int, distance, forward, backward, queries,
                                same_trajectory) -> tuple[torch.Tensor, torch.Tensor]:
        """The intervention and relational losses scaled as in RIA's code (`ria/dynamics/ria.py`
        of CR-Gjx/RIA; docs/upstream.md, "Models"): the intervention loss is, per member, the
        mean over all M x M pairs (itself included) of d times the same-trajectory mask, summed
        over the members; w comes from (d_fwd + d_bwd) / 2 over its std on the whole matrix; the
        relational loss is the mean over all pairs, summed over the members. One d averaged over
        the members stands for the per-member ones (the means are linear in it; w and its std
        are not)."""
        intervention = members * (distance * same_trajectory.to(distance.dtype)).mean()
        weights = similarity((forward + backward) / 2, self.options["tau"], over_all_pairs=True)
        relation = members * relational_loss(self.relation_head(queries, queries), same_trajectory, weights)
        return intervention, relation
