"""RIA (Guo et al., 2021; baselines.md): relational intervention among the z of a batch.

For pairs of z, the distance d is the direct effect of swapping one for the other in the
dynamics model over the batch's (s, a); the intervention loss pulls z of the same
trajectory together in that sense, and the relational loss, weighted by the intervention
similarity w = exp(-(d / std d) / tau), classifies same-trajectory pairs.
"""

from __future__ import annotations

import torch

from hpm.methods.base import Batch, EncoderMethod
from hpm.methods.relational import (RelationHead, direct_effect_distance, intervention_inputs, relation_subset,
                                    relational_loss, similarity)


class RIA(EncoderMethod):
    kind = "ria"
    defaults = {
        **EncoderMethod.defaults,
        "relation_hidden": [],          # RIA's head: one linear layer on [z_m, z_r]
        "tau": 0.6,
        "relation_weight": 1.0,
        "intervention_weight": 1.0,
        "relation_samples": 64,         # z per step in the pairwise terms (the direct effect is M^2 x N rows)
        "intervention_samples": 32,
    }

    def __init__(self, dims, options, dynamics_config=None):
        super().__init__(dims, options, dynamics_config)
        self.relation_head = RelationHead(self.context_dim, self.options["relation_hidden"])

    def loss(self, dynamics, batch: Batch) -> dict[str, torch.Tensor]:
        z = self.context(batch.histories, batch.log_factors)
        prediction = self.prediction_loss(dynamics, batch, z)
        queries, labels = relation_subset(z, batch.trajectory, self.options["relation_samples"])
        obs, actions = intervention_inputs(batch, self.options["intervention_samples"])
        distance = direct_effect_distance(dynamics, obs, actions, queries)
        same_trajectory = labels[:, None] == labels[None]
        not_self = ~torch.eye(len(labels), dtype=torch.bool, device=labels.device)
        pulled = same_trajectory & not_self
        intervention = distance[pulled].mean() if pulled.any() else distance.sum() * 0
        weights = similarity(distance, self.options["tau"])
        relation = relational_loss(self.relation_head(queries, queries), same_trajectory, weights, not_self)
        total = (prediction + self.options["relation_weight"] * relation
                 + self.options["intervention_weight"] * intervention)
        return {"total": total, "prediction": prediction, "relation": relation, "intervention": intervention}
