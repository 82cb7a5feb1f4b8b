"""The typed configs of the stages: dynamics model, planner, training run.

Plain dataclasses without torch, so that the workflow computes a run's fingerprint (which
evaluation jobs check a model file against) while it parses, without importing the engine.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from typing import Any

# Each config maps onto config sections (hpm.pipeline builds them from the config): their
# values, defaults included, live in config.yaml alone.


@dataclass(frozen=True)
class DynamicsConfig:
    """config key `model` (without history_length, a TrainConfig field)."""

    hidden: int
    layers: int
    ensemble_size: int
    probabilistic: bool
    activation: str
    # Not config keys: the probabilistic ensemble's fixed log-variance bounds (docs/upstream.md, "Models").
    max_logvar_init: float = 0.5
    min_logvar_init: float = -10.0
    logvar_bound_weight: float = 0.01


@dataclass(frozen=True)
class CEMConfig:
    """config key `planner` (without particles, rows_per_pass and precision, which belong to the
    rollout and the job)."""

    horizon: int
    population: int
    elites: int
    iterations: int
    alpha: float  # weight of the previous mean/variance in the update
    init_var: float

    def __post_init__(self):
        if not 0 < self.elites <= self.population:
            raise ValueError(f"planner: need 0 < elites <= population, got {self.elites} and {self.population}")


@dataclass(frozen=True)
class TrainConfig:
    """One training run: config keys `training`, `model`, `planner` and the run's env, method
    and settings (hpm.pipeline.train_spec)."""

    env: str
    method: str
    method_kind: str
    seed: int
    base_seed: int
    episode_length: int
    train_settings: list[dict[str, float]]
    method_options: dict[str, Any]
    dynamics: DynamicsConfig
    planner: CEMConfig
    particles: int
    rows_per_pass: int
    history_length: int
    iterations: int
    epochs: int
    batch_size: int  # transitions per ensemble member and step
    segment_length: int  # F: consecutive steps that share one z (docs/upstream.md: T-MCL and RIA use 5)
    segments_per_trajectory: int  # segments a batch draws from each trajectory it picks
    learning_rate: float
    weight_decay: float
    episodes_per_iteration: int

    def fingerprint(self) -> str:
        return hashlib.sha256(json.dumps(dataclasses.asdict(self), sort_keys=True).encode()).hexdigest()[:16]

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrainConfig:
        d = dict(d)
        d["dynamics"] = DynamicsConfig(**d["dynamics"])
        d["planner"] = CEMConfig(**d["planner"])
        return cls(**d)
