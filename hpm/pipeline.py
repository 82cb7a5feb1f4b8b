"""From the workflow config to what each stage needs: target paths and job specs.

Snakemake's rule files call these; so do tests and users who drive a stage by hand. It imports
no torch (hpm.catalog, hpm.specs): on a cluster every job parses the workflow twice.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from typing import Any

from hpm import artifacts, catalog
from hpm.config import planner_of
from hpm.settings import EVALUATION_SPLITS, SPLIT_FACTORS, setting_id, settings_of
from hpm.specs import ICEM_OPTIONS, CEMConfig, DynamicsConfig, TrainConfig

DATA_SPLITS = tuple(SPLIT_FACTORS)


def env_settings(config: Mapping, env: str, split: str) -> list[dict[str, float]]:
    return settings_of(config, catalog.env_parameters(env), split)


def data_path(env: str, split: str, setting: Mapping[str, float]) -> str:
    return artifacts.fill(artifacts.DATA, env=env, split=split, setting=setting_id(setting))


def data_files(config: Mapping, env: str, split: str) -> list[str]:
    return [data_path(env, split, s) for s in env_settings(config, env, split)]


def random_action_data(config: Mapping, env: str) -> list[str]:
    """The data files whose random-action episodes give an env's returns of random actions: its
    held-out episodes of the training settings and its test episodes."""
    return [path for split in EVALUATION_SPLITS for path in data_files(config, env, split)]


def random_returns_files(config: Mapping) -> list[str]:
    """Every env's returns of random actions (artifacts.RANDOM_RETURNS), which the report reads."""
    return [artifacts.fill(artifacts.RANDOM_RETURNS, env=env) for env in config["envs"]]


def method_entry(config: Mapping, method: str) -> dict[str, Any]:
    """The method table's entry: kind and options (without catalog.WORKFLOW_ENTRY_KEYS)."""
    return {key: value for key, value in config["method_table"][method].items()
            if key not in catalog.WORKFLOW_ENTRY_KEYS}


def learns_model(config: Mapping, method: str) -> bool:
    return catalog.method_kind(method_entry(config, method)["kind"]).learns_model


def has_embedding(config: Mapping, method: str) -> bool:
    """Whether the method learns a z that the embeddings and clustering stages score."""
    kind = catalog.method_kind(method_entry(config, method)["kind"])
    return kind.learns_model and kind.has_embedding


def method_applies(config: Mapping, env: str, method: str) -> bool:
    """An entry's `envs` limits where it runs."""
    return env in config["method_table"][method].get("envs", [env])


def method_seeds(config: Mapping, method: str) -> list[int]:
    """The seeds a method runs for: `seeds`, narrowed by its entry's `seeds` where it has one."""
    entry_seeds = config["method_table"][method].get("seeds", config["seeds"])
    return [seed for seed in config["seeds"] if seed in entry_seeds]


def runs(config: Mapping):
    """(env, method, seed) of every run the config asks for; true_dynamics is seed-independent but
    still run per seed, so that its return spread is measured like the others'."""
    for env in config["envs"]:
        for method in config["methods"]:
            if method_applies(config, env, method):
                for seed in method_seeds(config, method):
                    yield env, method, seed


def embedded_envs(config: Mapping) -> list[str]:
    """The envs where one of the paper's methods runs and learns a z: they get a PCA figure (Figure 3)."""
    return [env for env in config["envs"] if any(e == env and m in catalog.PAPER_METHODS and has_embedding(config, m)
                                                 for e, m, _ in runs(config))]


# The options Figure 5 varies, one at a time, from the paper's HPM (the method-table entry "hpm").
ABLATED_OPTIONS = ("top_k", "similarity")


def ablation_variants(config: Mapping) -> dict[str, dict[str, str]]:
    """Figure 5's variants among the method table's entries: per ablated option, value -> entry
    name, for the entries of kind hpm that differ from the "hpm" entry in that option alone
    (the "hpm" entry included, under its own value). Values are strings, as in JSON."""
    variants: dict[str, dict[str, str]] = {option: {} for option in ABLATED_OPTIONS}
    table = config["method_table"]
    if table.get("hpm", {}).get("kind") != "hpm":
        return variants
    defaults = catalog.method_kind("hpm").options

    def options(name):
        return {**defaults, **method_entry(config, name)}

    base = options("hpm")
    for name in ["hpm", *(n for n in table if n != "hpm" and table[n]["kind"] == "hpm")]:
        entry = options(name)
        for option in ABLATED_OPTIONS:
            if all(entry[o] == base[o] for o in entry if o != option):
                variants[option].setdefault(str(entry[option]), name)
    return variants


def run_dir(env: str, method: str, seed: int) -> str:
    return artifacts.fill(artifacts.RUN_DIR, env=env, method=method, seed=seed)


def run_file(template: str, env: str, method: str, seed: int) -> str:
    """One run's file: artifacts.MODEL, RETURNS, CLUSTERING, ... filled in."""
    return artifacts.fill(template, env=env, method=method, seed=seed)


def run_has(config: Mapping, method: str, template: str) -> bool:
    """Whether a run of `method` makes the run file `template` (artifacts.RETURNS, MODEL, ...)."""
    if template in (artifacts.MODEL, artifacts.TRAINING_LOG, artifacts.PREDICTION):
        return learns_model(config, method)
    if template in (artifacts.EMBEDDINGS, artifacts.CLUSTERING, artifacts.PCA):
        return has_embedding(config, method)
    if template == artifacts.RETURNS:
        return True
    raise ValueError(f"{template!r} is not a run file of hpm.artifacts")


def run_files(config: Mapping, template: str) -> list[str]:
    """The file `template` of every run that makes it, in the order of runs()."""
    return [run_file(template, env, method, seed) for env, method, seed in runs(config)
            if run_has(config, method, template)]


def collected_data(config: Mapping) -> list[str]:
    return [path for env in config["envs"] for split in DATA_SPLITS for path in data_files(config, env, split)]


def evaluation_targets(config: Mapping) -> list[str]:
    """Per run, the evaluation files that the report reads and that stand for the rest
    (clustering.csv is written after pca.csv)."""
    return [run_file(template, env, method, seed) for env, method, seed in runs(config)
            for template in (artifacts.RETURNS, artifacts.PREDICTION, artifacts.CLUSTERING)
            if run_has(config, method, template)]


def planner_spec(planner: Mapping[str, Any]) -> dict[str, Any]:
    """The planner keys a job is given: for CEM without iCEM's options, which it does not read,
    so that Snakemake's params (which rerun a job when they change) and the job's spec stay what
    they are when iCEM's options change (hpm.specs.CEMConfig)."""
    return {key: value for key, value in planner.items()
            if planner["kind"] == "icem" or key not in ICEM_OPTIONS}


def _model_and_planner(config: Mapping, env: str | None = None, **planner_overrides) -> dict[str, Any]:
    model = dict(config["model"])
    planner = planner_of(config, env)
    planner.pop("precision")  # how, not what: a job option (--precision), like `device`
    particles, rows_per_pass = planner.pop("particles"), planner.pop("rows_per_pass")
    return {
        "history_length": model.pop("history_length"),
        "dynamics": model,
        "particles": particles,
        "rows_per_pass": rows_per_pass,
        # overrides only replace CEMConfig's fields (a job key given as one is refused by it)
        "planner": planner_spec({**planner, **planner_overrides}),
    }


def train_spec(config: Mapping, env: str, method: str, seed: int) -> dict[str, Any]:
    entry = method_entry(config, method)
    kind = entry.pop("kind")
    training = dict(config["training"])
    return {
        "env": env, "method": method, "method_kind": kind,
        "method_options": catalog.run_options(kind, entry),
        "seed": int(seed), "base_seed": int(config["base_seed"]),
        "episode_length": int(config["episode_length"][env]),
        "train_settings": env_settings(config, env, "train"),
        **_model_and_planner(config, env), **training,
    }


def train_config(config: Mapping, env: str, method: str, seed: int, **overrides) -> TrainConfig:
    """The training run's typed config, with any field replaced (tests and benchmarks shrink it)."""
    return dataclasses.replace(TrainConfig.from_dict(train_spec(config, env, method, seed)), **overrides)


def dynamics_config(config: Mapping, **overrides) -> DynamicsConfig:
    """The config's dynamics model (key `model`), with any field replaced."""
    return dataclasses.replace(DynamicsConfig(**_model_and_planner(config)["dynamics"]), **overrides)


def planner_config(config: Mapping, env: str | None = None, **overrides) -> CEMConfig:
    """The config's planner (key `planner`, with `planner.by_env`'s entry for `env` where one is
    given), with any field replaced."""
    return CEMConfig(**_model_and_planner(config, env, **overrides)["planner"])


def train_fingerprint(config: Mapping, env: str, method: str, seed: int) -> str:
    """What the evaluation stages check a model file against (TrainConfig.fingerprint)."""
    return train_config(config, env, method, seed).fingerprint()


def returns_spec(config: Mapping, env: str, method: str, seed: int) -> dict[str, Any]:
    mp = _model_and_planner(config, env)
    return {
        "env_name": env, "method": method, "seed": int(seed), "base_seed": int(config["base_seed"]),
        "backend": catalog.method_kind(method_entry(config, method)["kind"]).planner,
        "splits": {split: env_settings(config, env, SPLIT_FACTORS[split])
                   for split in config["evaluation"]["return_splits"]},
        "episodes_per_setting": int(config["evaluation"]["episodes_per_setting"]),
        "episode_length": int(config["episode_length"][env]),
        "planner": mp["planner"], "history_length": mp["history_length"], "particles": mp["particles"],
        "rows_per_pass": mp["rows_per_pass"],
    }


def as_json(spec: Mapping[str, Any]) -> str:
    """A spec on one shell-safe line (no single quotes)."""
    text = json.dumps(spec)  # insertion order: settings keep their parameter order
    assert "'" not in text
    return text
