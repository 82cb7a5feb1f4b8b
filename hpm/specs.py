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


PLANNER_KINDS = ("cem", "icem")  # CEM as the baselines plan; iCEM (hpm.planning.icem)
ICEM_OPTIONS = ("noise_beta", "population_decay", "keep_elites", "bounds", "execute")
ICEM_BOUNDS = ("cap", "clip")  # iCEM's samples: CEM's variance cap, or clipped to the bounds (hpm.planning.icem)
ICEM_EXECUTE = ("best", "mean")  # what iCEM's MPC applies the first action of (hpm.planning.mpc)


def elites_problem(elites: int, population: int, population_key: str = "planner.population") -> str | None:
    """What is wrong with a planner's elites for its population (None: nothing); the config's
    check and CEMConfig's both ask this. `population_key`: where the population was set."""
    if elites < 1:
        return f"{elites} is not a positive number of elites"
    return None if elites <= population else f"elites {elites} exceed {population_key} {population}"


def particles_problem(particles: int, ensemble_size: int) -> str | None:
    """Each particle follows one member (particle r: member r mod E), so every member carries as
    many; the config's check and the model rollout's both ask this."""
    return None if particles % ensemble_size == 0 else (
        f"{particles} is not a multiple of model.ensemble_size {ensemble_size}")


@dataclass(frozen=True)
class CEMConfig:
    """config key `planner` (without particles, rows_per_pass and precision, which belong to the
    rollout and the job): the cross-entropy method, or iCEM with its five options. CEM does not
    read iCEM's options: a CEM planner holds None for them, whatever it was given, so that a CEM
    job's spec (and with it Snakemake's params, which rerun a job when they change) does not
    change when iCEM gains an option or config.yaml changes one (hpm.pipeline.planner_spec)."""

    kind: str  # one of PLANNER_KINDS
    horizon: int
    population: int
    elites: int
    iterations: int
    alpha: float  # weight of the previous mean/variance in the update
    init_var: float
    noise_beta: float | None = None  # iCEM: exponent of the noise's power spectrum along the horizon (0: white)
    population_decay: float | None = None  # iCEM: iteration i samples population / decay^i (at least 2 x elites)
    keep_elites: float | None = None  # iCEM: fraction of the elites carried to the next iteration and env step
    bounds: str | None = None  # iCEM: one of ICEM_BOUNDS, how the samples are kept within the action bounds
    execute: str | None = None  # iCEM: one of ICEM_EXECUTE, the best sequence seen or the Gaussian's mean (as CEM)

    def __post_init__(self):
        if self.kind not in PLANNER_KINDS:
            raise ValueError(f"planner: kind {self.kind!r} is not one of {', '.join(PLANNER_KINDS)}")
        if self.kind == "cem":
            for name in ICEM_OPTIONS:  # not read: dropped, so that equal CEM planners compare equal
                object.__setattr__(self, name, None)
        else:
            missing = [name for name in ICEM_OPTIONS if getattr(self, name) is None]
            if missing:
                raise ValueError(f"planner: kind 'icem' needs {', '.join('planner.' + m for m in missing)}")
            if self.bounds not in ICEM_BOUNDS:
                raise ValueError(f"planner: bounds {self.bounds!r} is not one of {', '.join(ICEM_BOUNDS)}")
            if self.execute not in ICEM_EXECUTE:
                raise ValueError(f"planner: execute {self.execute!r} is not one of {', '.join(ICEM_EXECUTE)}")
            if not 0 <= self.keep_elites <= 1:
                raise ValueError(f"planner.keep_elites: {self.keep_elites} is not a fraction between 0 and 1")
            if self.population_decay < 1:
                raise ValueError(f"planner.population_decay: {self.population_decay} is under 1 (the population "
                                 f"would grow)")
            if self.noise_beta < 0:
                raise ValueError(f"planner.noise_beta: {self.noise_beta} is negative")
        problem = elites_problem(self.elites, self.population)
        if problem:
            raise ValueError(f"planner.elites: {problem}")

    def identity(self) -> dict[str, Any]:
        """What the planner computes with: every field, but for CEM neither its kind nor iCEM's
        options, which it does not read (so a CEM run's fingerprint does not depend on them, and
        is what it was before iCEM existed)."""
        fields = dataclasses.asdict(self)
        if self.kind == "cem":
            for name in ("kind", *ICEM_OPTIONS):
                del fields[name]
        return fields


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
        fields = {**dataclasses.asdict(self), "planner": self.planner.identity()}
        return hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()[:16]

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrainConfig:
        d = dict(d)
        d["dynamics"] = DynamicsConfig(**d["dynamics"])
        planner = dict(d["planner"])
        if planner["kind"] == "icem":  # an iCEM model saved before `bounds` and `execute` planned with cap and best
            planner = {"bounds": "cap", "execute": "best", **planner}
        d["planner"] = CEMConfig(**planner)
        return cls(**d)
