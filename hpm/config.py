"""Config validation: one clear error naming the offending key, before any job runs.

The schema (workflow/schemas/config.schema.yaml) is the single statement of what a config
may hold; this module only applies it and words the first violation as
``config key 'settings.factors.test': [] should be non-empty``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import jsonschema
import yaml

from hpm import catalog, precision

DEFAULT_SCHEMA = Path(__file__).resolve().parent.parent / "workflow" / "schemas" / "config.schema.yaml"


class ConfigError(ValueError):
    pass


def _key(path) -> str:
    return ".".join(str(part) for part in path) or "(top level)"


def validate_config(config: Mapping[str, Any], schema_path: str | Path = DEFAULT_SCHEMA) -> None:
    with open(schema_path) as handle:
        schema = yaml.safe_load(handle)
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(dict(config)), key=lambda e: (list(e.absolute_path), e.message))
    if errors:
        error = jsonschema.exceptions.best_match(errors)
        more = f" (and {len(errors) - 1} more problem(s))" if len(errors) > 1 else ""
        raise ConfigError(f"invalid config: config key '{_key(error.absolute_path)}': {error.message}{more}")
    _check_relations(config)


def _check_relations(config: Mapping[str, Any]) -> None:
    """What the schema cannot say: keys that must agree with each other."""
    for i, method in enumerate(config["methods"]):
        if method not in config["method_table"]:
            raise ConfigError(f"invalid config: config key 'methods.{i}': method {method!r} is not in method_table "
                              f"(known: {', '.join(config['method_table'])})")
    for name, entry in config["method_table"].items():
        allowed = catalog.KINDS[entry["kind"]].options
        for option in entry:
            if option not in ("kind", "envs") and option not in allowed:
                raise ConfigError(f"invalid config: config key 'method_table.{name}.{option}': kind {entry['kind']!r} "
                                  f"has no option {option!r} (its options: {', '.join(allowed) or 'none'})")
    planner, model = config["planner"], config["model"]
    if planner["elites"] > planner["population"]:
        raise ConfigError(f"invalid config: config key 'planner.elites': {planner['elites']} exceeds "
                          f"planner.population {planner['population']}")
    try:
        precision.check_precision_config(planner["precision"], config["device"])
    except ValueError as error:
        raise ConfigError(f"invalid config: {error}") from None
    if planner["particles"] % model["ensemble_size"]:
        raise ConfigError(f"invalid config: config key 'planner.particles': {planner['particles']} is not a multiple "
                          f"of model.ensemble_size {model['ensemble_size']}")


def load_config(*paths: str | Path) -> dict[str, Any]:
    """config.yaml and overlays deep-merged in order (as snakemake --configfile does), validated."""
    merged: dict[str, Any] = {}
    for path in paths:
        with open(path) as handle:
            _deep_merge(merged, yaml.safe_load(handle) or {})
    validate_config(merged)
    return merged


def _deep_merge(into: dict, overlay: Mapping) -> None:
    for key, value in overlay.items():
        if isinstance(value, Mapping) and isinstance(into.get(key), dict):
            _deep_merge(into[key], value)
        else:
            into[key] = value
