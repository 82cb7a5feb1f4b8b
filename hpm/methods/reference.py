"""Reference methods that learn no context beyond the prediction loss."""

from __future__ import annotations

from hpm.methods.base import EncoderMethod, Method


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


class PredictionContext(EncoderMethod):
    """A context encoder over the history, trained by the prediction loss alone."""

    kind = "context"
