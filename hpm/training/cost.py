"""What a fit step costs in floating-point operations: torch's FlopCounterMode over one epoch of
the train stage's fit (every matmul of the forward passes and of the backward, as autograd runs
them), divided by the epoch's steps. Elementwise work (activations, the loss terms, Adam) is not
counted: a step's rate is set against the matmul's (benchmarks/fit_cost.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode

from hpm.data.transitions import TransitionSet
from hpm.specs import TrainConfig
from hpm.training.loop import SegmentSampler, fit


def fit_step_flops(world, optimizer: torch.optim.Optimizer, data: TransitionSet, config: TrainConfig,
                   rng: np.random.Generator, iteration: int = 0) -> float:
    """The matmul FLOPs of one fit step of `world` on `data`, averaged over one epoch that it
    trains (so a term recomputed every few steps, HPM's similarity, counts at its share)."""
    steps = SegmentSampler(data, config, world.dynamics.ensemble_size).steps_per_epoch
    with FlopCounterMode(display=False) as counter:
        fit(world, optimizer, data, dataclasses.replace(config, epochs=1), rng, iteration)
    return counter.get_total_flops() / steps
