"""Reference methods that learn no context beyond the prediction loss."""

from __future__ import annotations

import torch

from hpm.methods.base import Method
from hpm.models.context import ContextEncoder


class Vanilla(Method):
    """No context: one model for every setting."""

    kind = "vanilla"

    @property
    def context_dim(self):
        return 0

    def context(self, histories, log_factors):
        return histories.new_zeros(histories.shape[:-2] + (0,))


class Oracle(Method):
    """z is the true setting, as log scale factors: the upper bound of context learning."""

    kind = "oracle"

    @property
    def context_dim(self):
        return self.dims.n_params

    def context(self, histories, log_factors):
        return log_factors


class PredictionContext(Method):
    """A context encoder over the history, trained by the prediction loss alone."""

    kind = "context"

    def __init__(self, dims, options):
        super().__init__(dims, options)
        self.encoder = ContextEncoder(dims.history_length, dims.obs_dim + dims.act_dim,
                                      int(options.get("context_dim", 10)), tuple(options.get("encoder_hidden", (256, 128, 64))))

    @property
    def context_dim(self):
        return self.encoder.net[-1].out_features

    def context(self, histories, log_factors):
        return self.encoder(histories)


class TrueDynamics(Method):
    """Plans in the true simulator; learns nothing (see hpm.planning.rollouts.TrueRollout)."""

    kind = "true_dynamics"
    learns_model = False

    @property
    def context_dim(self):
        return 0

    def context(self, histories, log_factors):
        raise RuntimeError("true_dynamics has no learned context")
