"""The improved cross-entropy method (iCEM; Pinneri et al., 2020, "Sample-efficient Cross-Entropy
Method for Real-time Planning"), for many problems at once, as `planner.kind: icem`.

Against CEM (hpm.planning.cem), whose Gaussian, variance cap (`bounds: cap`) and update it keeps:
- the samples' noise is coloured: Gaussian with power spectrum 1/f^beta along the horizon, so
  that a sampled sequence's actions are correlated in time (beta = 0: white, CEM's noise);
- the population shrinks over the iterations, population / decay^i, never below 2 x elites;
- the best `keep_elites` fraction of each iteration's elites joins the next iteration's
  population, and at the first iteration of an env step the previous step's elites join,
  shifted by one step (their last action 0, as the warm start's);
- with elites kept, the mean joins the last iteration's population too; the best sequence seen
  in any iteration is what is executed (CEM executes the mean; `execute: mean` does so too);
- with `bounds: clip` the samples are drawn with the variance uncapped and clipped to the action
  bounds, as the iCEM paper and mbrl-lib's ICEMOptimizer do; `cap` keeps CEM's variance cap.
With beta = 0, no decay, no elites kept and the cap, its means are CEM's, draw for draw.
docs/methods.md ("Planner") says how it is used; mbrl-lib's ICEMOptimizer is the reference
implementation the benchmarks compare against.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import torch

from hpm.planning.cem import Objective, capped_variance, truncated_noise, update
from hpm.specs import CEMConfig


def coloured_noise(beta: float, shape: tuple[int, ...], horizon: int, generator: torch.Generator) -> torch.Tensor:
    """Standard-normal noise (*shape, horizon) whose power spectrum along the last axis is
    1/f^beta (Timmer and Koenig, 1995): random Fourier coefficients scaled by f^(-beta/2) (the
    lowest frequency 1/horizon standing in for f = 0), transformed back and scaled to unit
    variance. Every frequency's coefficient has the expected power its scale sets, the real ones
    (the mean and, for an even horizon, the Nyquist term) included, as the `colorednoise` package
    the iCEM paper used draws them; beta = 0 is white noise. Drawn from `generator` alone."""
    frequencies = torch.fft.rfftfreq(horizon)
    frequencies[0] = frequencies[1] if horizon > 1 else 1.0
    scale = frequencies ** (-beta / 2)
    real = torch.randn(shape + (len(frequencies),), generator=generator) * scale
    imaginary = torch.randn(shape + (len(frequencies),), generator=generator) * scale
    # the mean and (for an even horizon) the Nyquist term are real: their one part carries the
    # power of a complex coefficient's two
    real_terms = [0, len(frequencies) - 1] if horizon % 2 == 0 and horizon > 1 else [0]
    imaginary[..., real_terms] = 0
    real[..., real_terms] *= math.sqrt(2)
    # the variance of each output sample, (2 s_0^2 + 4 sum of the inner s_f^2 + 2 s_nyquist^2) / horizon^2:
    # an inner coefficient appears twice (with its conjugate) and has a real and an imaginary part
    weights = 4 * scale**2
    weights[real_terms] = 2 * scale[real_terms] ** 2
    noise = torch.fft.irfft(torch.complex(real, imaginary), n=horizon)
    return noise / torch.sqrt(weights.sum() / horizon**2)


@dataclass
class ICEMResult:
    mean: torch.Tensor  # (N, H, A): the Gaussian's mean after the last iteration (the next warm start)
    best: torch.Tensor  # (N, H, A): the best sequence seen, which is executed
    elites: torch.Tensor  # (N, K, H, A): the last iteration's elites, best first


def population_sizes(config: CEMConfig) -> list[int]:
    """Samples drawn per iteration: population / decay^i, at least 2 x elites (and the population
    itself when that is smaller), rounded up."""
    floor = min(config.population, 2 * config.elites)
    return [max(floor, math.ceil(config.population / config.population_decay**i)) for i in range(config.iterations)]


def samples_per_step(config: CEMConfig) -> int:
    """Candidate sequences one env step evaluates once an episode is under way: every iteration's
    population, the elites carried into each iteration (from the previous step into the first),
    and the mean added at the last iteration where elites are carried."""
    keep = math.ceil(config.keep_elites * config.elites)
    return sum(population_sizes(config)) + keep * config.iterations + (1 if keep else 0)


def _noise(config: CEMConfig, n: int, population: int, shape: tuple[int, int],
           generators: Sequence[torch.Generator], dtype: torch.dtype) -> torch.Tensor:
    horizon, act_dim = shape
    if config.noise_beta == 0:
        return truncated_noise(n, population, shape, generators, dtype)
    noise = torch.stack([coloured_noise(config.noise_beta, (population, act_dim), horizon, g) for g in generators])
    return noise.transpose(-1, -2).clamp(-2.0, 2.0).to(dtype)  # (N, P, H, A), within 2 std as CEM's truncation


def optimize(objective: Objective, mean: torch.Tensor, config: CEMConfig, generators: Sequence[torch.Generator],
             previous_elites: torch.Tensor | None = None, lower: float = -1.0, upper: float = 1.0) -> ICEMResult:
    """iCEM from initial means (N, H, A), with the previous env step's elites (N, K, H, A), already
    shifted, or None at an episode's start."""
    n = mean.shape[0]
    if len(generators) != n:
        raise ValueError(f"one generator per problem: {len(generators)} for {n}")
    var = torch.full_like(mean, config.init_var)
    keep = math.ceil(config.keep_elites * config.elites)
    best_value = torch.full((n,), -torch.inf, device=mean.device)
    best = mean.clone()
    carried = previous_elites[:, :keep] if previous_elites is not None and keep else None
    elites = None
    sizes = population_sizes(config)
    for i, size in enumerate(sizes):
        noise = _noise(config, n, size, mean.shape[1:], generators, mean.dtype).to(mean.device)
        if config.bounds == "cap":
            samples = mean[:, None] + capped_variance(mean, var, lower, upper).sqrt()[:, None] * noise
        else:  # the iCEM paper's: samples clipped, so that a mean near a bound keeps its spread
            samples = (mean[:, None] + var.sqrt()[:, None] * noise).clamp(lower, upper)
        extra = [carried] if carried is not None else []
        if i == len(sizes) - 1 and keep:  # the mean is reused too, where elites are
            extra.append(mean[:, None])
        samples = torch.cat([samples, *extra], dim=1) if extra else samples
        top_values, elites, mean, var = update(samples, objective(samples), mean, var, config)
        improved = top_values[:, 0] > best_value
        best = torch.where(improved[:, None, None], elites[:, 0], best)
        best_value = torch.where(improved, top_values[:, 0], best_value)
        carried = elites[:, :keep] if keep else None
    return ICEMResult(mean, best, elites)
