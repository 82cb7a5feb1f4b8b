"""TMCL (Seo et al., 2020; docs/upstream.md, "Models"; our choices: docs/methods.md), the
no-adaptation version the paper compares with.

A context encoder's z feeds a dynamics trunk with several prediction heads. Training is
winner-takes-all per trajectory segment: only the head with the lowest loss on a segment
is trained on it (all heads during the first iterations). For planning, the head with the
lowest one-step error on the recent history is picked; the context the dynamics model gets
is [z, one-hot head] (hpm.models.dynamics.DynamicsModel with heads > 1).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from hpm.methods.base import Batch, EncoderMethod


class TMCL(EncoderMethod):
    kind = "tmcl"

    def __init__(self, dims, options):
        super().__init__(dims, options)  # heads >= 2: the schema's (hpm.catalog.OPTION_TYPES)
        self.iteration = 0

    @property
    def prediction_heads(self) -> int:
        return int(self.options["heads"])

    @property
    def context_dim(self):
        return super().context_dim + self.prediction_heads

    def context(self, histories, log_factors):
        raise RuntimeError("tmcl's context needs the dynamics model to pick a head: use online_context")

    def prepare_fit(self, iteration, data):
        self.iteration = iteration

    def head_losses(self, dynamics, obs, actions, next_obs, z) -> torch.Tensor:
        """Per-sample loss of every head (E, B, heads)."""
        mean, logvar = dynamics.head_outputs(obs, actions, z)
        return dynamics.sample_losses(mean, logvar, dynamics.normalized_target(obs, next_obs)[..., None, :])

    def loss(self, dynamics, batch: Batch):
        z = self.encoder(batch.histories)
        per_step = self.head_losses(dynamics, batch.steps(batch.obs), batch.steps(batch.actions),
                                    batch.steps(batch.next_obs), batch.per_step(z))
        per_segment = per_step.unflatten(1, batch.obs.shape[1:3]).mean(2)  # (E, S, heads)
        if self.iteration < self.options["warmup_iterations"]:
            chosen = per_segment.mean(-1)
        else:  # winner takes all: the gradient reaches only the best head of each segment
            chosen = per_segment.gather(-1, per_segment.detach().argmin(-1, keepdim=True))[..., 0]
        prediction = chosen.mean(1).sum() + dynamics.bound_penalty()
        return {"total": prediction, "prediction": prediction}

    def online_context(self, world, obs, raw_histories, log_factors):
        """[z, one-hot of the head with the lowest error on the history's transitions]: (N, d),
        one head for every member by the summed loss; with `head_choice: upstream`, (N, E, d),
        each member's own head by its expected squared error in raw deltas (docs/methods.md)."""
        dynamics = world.dynamics
        z = self.encoder(world.normalize_history(raw_histories))
        n, k, _ = raw_histories.shape
        deltas, actions = raw_histories.split([world.dims.obs_dim, world.dims.act_dim], dim=-1)
        # The history holds (s_{t'+1} - s_{t'}, a_{t'}); walking back from s_t recovers s_{t'}.
        states = obs[:, None] - deltas.flip(1).cumsum(1).flip(1)
        valid = (raw_histories != 0).any(-1)  # zero rows pad the episode start
        members = dynamics.ensemble_size
        def rows(x):
            return x.reshape(1, n * k, x.shape[-1]).expand(members, -1, -1)
        z_rows = rows(z[:, None].expand(n, k, z.shape[-1]))
        if self.options["head_choice"] == "upstream":
            errors = self.member_head_errors(dynamics, rows(states), rows(actions), rows(deltas), z_rows)
            errors = (errors.reshape(members, n, k, -1) * valid[..., None]).sum(2)  # (E, N, heads)
            head = F.one_hot(errors.argmin(-1), self.prediction_heads).to(z.dtype).transpose(0, 1)
            return torch.cat([z[:, None].expand(n, members, z.shape[-1]), head], dim=-1)
        losses = self.head_losses(dynamics, rows(states), rows(actions), rows(states + deltas),
                                  z_rows).mean(0)  # (N * K, heads)
        errors = (losses.reshape(n, k, -1) * valid[..., None]).sum(1)
        head = F.one_hot(errors.argmin(-1), self.prediction_heads).to(z.dtype)
        return torch.cat([z, head], dim=-1)

    @staticmethod
    def member_head_errors(dynamics, obs, actions, deltas, z) -> torch.Tensor:
        """T-MCL's code's head score (`select_best_head`, docs/upstream.md "Models"), per member
        and head (E, B, heads): the squared error of a sampled raw-delta prediction, averaged
        over state dims. Its expectation over the sample is taken here, (mu - delta)^2 + sigma^2
        in raw units, so that the choice does not depend on a draw."""
        mean, logvar = dynamics.head_outputs(obs, actions, z)  # (E, B, heads, obs_dim), normalised
        normalizer = dynamics.delta_normalizer
        errors = (normalizer.denormalize(mean) - deltas[..., None, :]) ** 2
        if logvar is not None:
            errors = errors + torch.exp(logvar) * normalizer.std ** 2
        return errors.mean(-1)

    def embedding(self, world, obs, raw_histories, log_factors):
        return self.encoder(world.normalize_history(raw_histories))
