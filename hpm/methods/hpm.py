"""HPM: hierarchical prototypes (the paper, section 3 and appendix A.6).

Trajectory labels are known, environment labels are not. Each training trajectory owns a
learnable trajectory prototype; environment prototypes are built from them by similarity
(Eq. 1); the context encoder's z is drawn to both levels and to the z of its own trajectory
by the prototypical relational loss (Eq. 3); encoder z and prototypes both serve the
prediction loss (Eq. 4), which keeps the prototypes meaningful.
"""

from __future__ import annotations

import torch
from torch import nn

from hpm.methods.base import Batch, EncoderMethod
from hpm.methods.relational import (
    RelationHead,
    direct_effect_distance,
    euclidean_distance,
    intervention_inputs,
    relation_subset,
    relational_loss,
    similarity,
)


def environment_prototypes(trajectory_prototypes: torch.Tensor, weights: torch.Tensor, k: int) -> torch.Tensor:
    """Eq. 1: c_env_i = mean of the top-k trajectory prototypes most similar to c_tra_i,
    itself included (so k = 1 gives c_env = c_tra). weights: (P, P) similarities."""
    p = len(trajectory_prototypes)
    ranking = weights.detach().clone()
    ranking.fill_diagonal_(float("inf"))  # a prototype is always its own nearest
    top = ranking.topk(min(k, p), dim=1).indices  # (P, k)
    return trajectory_prototypes[top].mean(dim=1)


class HPM(EncoderMethod):
    kind = "hpm"

    def __init__(self, dims, options):
        super().__init__(dims, options)  # similarity cde or euclidean: the schema's (hpm.catalog.OPTION_TYPES)
        if dims.num_trajectories < 1:
            raise ValueError("hpm needs the number of training trajectories (Dims.num_trajectories) for its prototypes")
        # Small random prototypes: distinct from the start, on the scale of a fresh encoder's z.
        self.trajectory_prototypes = nn.Parameter(0.1 * torch.randn(dims.num_trajectories, self.context_dim))
        self.relation_head = RelationHead(self.context_dim, self.options["relation_hidden"])
        self.seen_trajectories = None  # set by prepare_fit; until then every prototype is in use
        self.similarity_cache = None  # similarity_refresh > 1: the last targets and their age in steps

    def prepare_fit(self, iteration, data):
        # Environment prototypes are built among the prototypes of every trajectory so far:
        # a minibatch holds too few trajectories per environment for its top-k alone.
        self.seen_trajectories = data.num_trajectories
        self.similarity_cache = None  # a fit starts from fresh weights, so a resumed run repeats it
        if self.seen_trajectories > len(self.trajectory_prototypes):
            raise ValueError(f"{self.seen_trajectories} trajectories but prototypes for "
                             f"{len(self.trajectory_prototypes)} (the run's planned total)")

    def cached_similarity(self, dynamics, pool: torch.Tensor, batch: Batch, refresh: int):
        """The pool's similarity weights (P, P) and the distances among the pool's environment
        prototypes (P, P), recomputed every `refresh` steps and at each fit. Both are targets,
        and with hundreds of trajectories their direct effects (P x intervention_samples rows
        per member) cost several times the step itself, while the prototypes move little in a
        few steps (docs/performance.md, "HPM's similarity refresh")."""
        cache = self.similarity_cache  # reset by prepare_fit, the only place the pool grows
        if cache is None or cache["age"] >= refresh:
            pool_weights = similarity(self.prototype_distance(dynamics, pool, batch), self.options["beta"])
            env_all = environment_prototypes(pool, pool_weights, int(self.options["top_k"]))
            cache = {"age": 0, "weights": pool_weights,
                     "env_distance": self.prototype_distance(dynamics, env_all, batch)}
            self.similarity_cache = cache
        cache["age"] += 1
        return cache["weights"], cache["env_distance"]

    def prototype_distance(self, dynamics, prototypes: torch.Tensor, batch: Batch) -> torch.Tensor:
        if self.options["similarity"] == "euclidean":
            return euclidean_distance(prototypes)
        obs, actions, _ = intervention_inputs(batch, self.options["intervention_samples"])
        return direct_effect_distance(dynamics, obs, actions, prototypes)

    def loss(self, dynamics, batch: Batch) -> dict[str, torch.Tensor]:
        seen = self.seen_trajectories or len(self.trajectory_prototypes)
        if int(batch.trajectory.max()) >= seen:
            raise ValueError(f"trajectory {int(batch.trajectory.max())} has no prototype ({seen} in use)")
        z = self.context(batch.histories, batch.log_factors)  # (E, S, d)
        prediction = self.prediction_loss(dynamics, batch, z)
        # Eq. 4 for the prototypes; the shared log-variance bound penalty is already counted once.
        prototype_prediction = self.prediction_loss(dynamics, batch, self.trajectory_prototypes[batch.trajectory],
                                                    bound=False)

        queries, labels = relation_subset(z, batch.trajectory, self.options["relation_samples"])
        present, own = torch.unique(labels, return_inverse=True)  # own[i]: z_i's prototype among `present`
        pool = self.trajectory_prototypes[:seen]
        refresh = int(self.options["similarity_refresh"])
        with torch.no_grad():  # the weights and the top-k choice are targets, not trained through
            if refresh == 1:
                pool_weights = similarity(self.prototype_distance(dynamics, pool, batch), self.options["beta"])
            else:
                pool_weights, env_distance = self.cached_similarity(dynamics, pool, batch, refresh)
        prototypes = pool[present]  # (P, d)
        weights = pool_weights[present][:, present]
        env_prototypes = environment_prototypes(pool, pool_weights, int(self.options["top_k"]))[present]
        with torch.no_grad():
            if refresh == 1:
                env_distance_present = self.prototype_distance(dynamics, env_prototypes, batch)
            else:
                env_distance_present = env_distance[present][:, present]
            env_weights = similarity(env_distance_present, self.options["beta"])

        positive = own[:, None] == torch.arange(len(present), device=own.device)[None]  # (M, P)
        to_trajectory = relational_loss(self.relation_head(queries, prototypes), positive, weights[own])
        to_environment = relational_loss(self.relation_head(queries, env_prototypes), positive, env_weights[own])
        same_trajectory = labels[:, None] == labels[None]
        not_self = ~torch.eye(len(labels), dtype=torch.bool, device=labels.device)
        among_z = relational_loss(self.relation_head(queries, queries), same_trajectory, weights[own][:, own], not_self)

        relation = to_trajectory + to_environment + among_z
        total = (prediction + self.options["prototype_prediction_weight"] * prototype_prediction
                 + self.options["relation_weight"] * relation)
        return {"total": total, "prediction": prediction, "prototype_prediction": prototype_prediction,
                "relation_trajectory": to_trajectory, "relation_environment": to_environment,
                "relation_z": among_z}
