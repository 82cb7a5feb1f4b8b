"""The typed configs of the stages: dynamics model, planner, training run.

Plain dataclasses without torch, so that the workflow computes a run's fingerprint (which
evaluation jobs check a model file against) while it parses, without importing the engine.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class DynamicsConfig:
    hidden: int = 200
    layers: int = 4
    ensemble_size: int = 5
    probabilistic: bool = True
    activation: str = "swish"
    max_logvar_init: float = 0.5
    min_logvar_init: float = -10.0
    logvar_bound_weight: float = 0.01


@dataclass(frozen=True)
class CEMConfig:
    horizon: int = 30
    population: int = 200
    elites: int = 50
    iterations: int = 5
    alpha: float = 0.1  # weight of the previous mean/variance in the update
    init_var: float = 0.25

    def __post_init__(self):
        if not 0 < self.elites <= self.population:
            raise ValueError(f"planner: need 0 < elites <= population, got {self.elites} and {self.population}")


@dataclass(frozen=True)
class TrainConfig:
    env: str
    method: str
    method_kind: str
    seed: int
    base_seed: int
    episode_length: int
    train_settings: list[dict[str, float]]
    method_options: dict[str, Any] = field(default_factory=dict)
    dynamics: DynamicsConfig = DynamicsConfig()
    planner: CEMConfig = CEMConfig()
    particles: int = 20
    rows_per_pass: int = 0
    history_length: int = 10
    iterations: int = 20
    epochs: int = 50
    batch_size: int = 256  # transitions per ensemble member and step
    segment_length: int = 5  # F: consecutive steps that share one z (docs/upstream.md: T-MCL and RIA use 5)
    segments_per_trajectory: int = 4  # segments a batch draws from each trajectory it picks
    learning_rate: float = 1e-3
    weight_decay: float = 0.0
    episodes_per_iteration: int = 10

    def fingerprint(self) -> str:
        return hashlib.sha256(json.dumps(dataclasses.asdict(self), sort_keys=True).encode()).hexdigest()[:16]

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrainConfig:
        d = dict(d)
        d["dynamics"] = DynamicsConfig(**d.get("dynamics", {}))
        d["planner"] = CEMConfig(**d.get("planner", {}))
        return cls(**d)
