"""CaDM (Lee et al., 2020; docs/upstream.md, "Models"; our choices: docs/methods.md): a
backward dynamics model beside the forward one.

The backward model predicts s_t from (s_{t+1}, a_t, z); its loss trains the encoder's z
together with the forward prediction loss: total = forward + backward_weight * backward.
"""

from __future__ import annotations

import dataclasses

from hpm.methods.base import Batch, EncoderMethod
from hpm.models.dynamics import DynamicsModel
from hpm.specs import DynamicsConfig


class CaDM(EncoderMethod):
    kind = "cadm"
    builds_like_dynamics = True  # its backward model copies the forward one's architecture

    def __init__(self, dims, options, dynamics_config: DynamicsConfig):
        super().__init__(dims, options)
        # The forward model's architecture, deterministic (an MSE loss), member for member.
        # Its "obs" is s_{t+1} and its target delta s_t - s_{t+1}.
        config = dataclasses.replace(dynamics_config, probabilistic=False)
        self.backward_model = DynamicsModel(dims.obs_dim, dims.act_dim, self.context_dim, config)

    def prepare_fit(self, iteration, data):
        self.backward_model.fit_normalizers(data.next_observations, data.observations)

    def prediction_terms(self, dynamics, batch: Batch, z) -> dict:
        prediction = self.prediction_loss(dynamics, batch, z)
        backward = self.backward_model.loss(batch.steps(batch.next_obs), batch.steps(batch.actions),
                                            batch.per_step(z), batch.steps(batch.obs)).sum()
        total = prediction + self.options["backward_weight"] * backward
        return {"total": total, "prediction": prediction, "backward": backward}

    def loss(self, dynamics, batch: Batch):
        return self.prediction_terms(dynamics, batch, self.context(batch.histories, batch.log_factors))
