"""Config validation: one clear error naming the offending key, before any job runs.

The schema (workflow/schemas/config.schema.yaml, completed from hpm.catalog by
`config_schema`) is the single statement of what a config may hold; this module applies it and
words the first violation as ``config key 'settings.factors.test': [] should be non-empty``.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from hpm import catalog, precision, specs

DEFAULT_SCHEMA = Path(__file__).resolve().parent.parent / "workflow" / "schemas" / "config.schema.yaml"
DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "config.yaml"  # the paper's protocol


class ConfigError(ValueError):
    pass


def _key(path) -> str:
    return ".".join(str(part) for part in path) or "(top level)"


def config_schema(schema_path: str | Path = DEFAULT_SCHEMA) -> dict[str, Any]:
    """The schema file with the definitions that hpm.catalog declares: env names, a positive
    integer per env, and each method kind's options (their types: catalog.OPTION_TYPES)."""
    with open(schema_path) as handle:
        schema = yaml.safe_load(handle)
    defs = schema["$defs"]
    planner = schema["properties"]["planner"]["properties"]
    planner["kind"]["enum"] = list(specs.PLANNER_KINDS)
    planner["bounds"]["enum"] = list(specs.ICEM_BOUNDS)
    planner["execute"]["enum"] = list(specs.ICEM_EXECUTE)
    # an env's planner overrides take the planner's own keys, checked as strictly; precision is
    # a job option, not per env
    overridable = {key: value for key, value in planner.items() if key not in ("precision", "by_env")}
    planner["by_env"].update({
        "type": "object", "additionalProperties": False,
        "properties": {env: {"type": "object", "additionalProperties": False, "properties": overridable}
                       for env in catalog.ENV_NAMES},
    })
    defs["env_name"] = {"enum": list(catalog.ENV_NAMES)}
    # a method's name is a path part and a wildcard (hpm.catalog)
    method_name = {"type": "string", "pattern": f"^{catalog.METHOD_NAME_PATTERN}$"}
    schema["properties"]["methods"]["items"] = method_name
    schema["properties"]["method_table"]["propertyNames"] = method_name
    defs["per_env_positive_int"] = {
        "type": "object", "additionalProperties": False, "required": list(catalog.ENV_NAMES),
        "properties": {env: {"$ref": "#/$defs/positive_int"} for env in catalog.ENV_NAMES},
    }
    common = {
        "kind": {"enum": list(catalog.KINDS)},
        "envs": {"description": "run this entry on these envs only (default all)", "type": "array", "minItems": 1,
                 "uniqueItems": True, "items": {"$ref": "#/$defs/env_name"}},
        # a slice that runs some methods for more seeds than others (a seed of `seeds` only)
        "seeds": {**schema["properties"]["seeds"], "description": "run this entry for these of `seeds` only "
                                                                  "(default all)"},
    }
    def options_of(kind: catalog.MethodKind) -> dict[str, Any]:
        return {option: catalog.OPTION_TYPES[option] for option in kind.options}

    defs["method_entry"] = {
        "type": "object", "required": ["kind"], "properties": common,
        # each kind takes its own options and no other
        "allOf": [{"if": {"required": ["kind"], "properties": {"kind": {"const": name}}},
                   "then": {"properties": {**common, **options_of(kind)}, "additionalProperties": False}}
                  for name, kind in catalog.KINDS.items()],
    }
    return schema


def check_method_options(kind: str, options: Mapping[str, Any]) -> None:
    """A method's options against its kind's block of the schema (types, bounds, unknown
    options): the check a config's method_table gets, for a model built in code."""
    workflow_keys = [key for key in catalog.WORKFLOW_ENTRY_KEYS if key in options]
    if workflow_keys:  # the schema's entry block takes them, a model does not
        known = catalog.method_kind(kind).options
        raise ValueError(f"method kind {kind!r} has no option(s) {', '.join(workflow_keys)} (method_table keys "
                         f"that only the workflow reads); its options: {', '.join(known) or 'none'}")
    error = jsonschema.exceptions.best_match(_method_entry_validator().iter_errors({"kind": kind, **options}))
    if error is None:
        return
    if error.validator == "additionalProperties":
        known = catalog.method_kind(kind).options
        raise ValueError(f"method kind {kind!r} has no option(s) {', '.join(sorted(set(options) - set(known)))}; "
                         f"its options: {', '.join(known) or 'none'}")
    raise ValueError(f"method kind {kind!r} option '{_key(error.absolute_path)}': {error.message}")


# JSON Schema's "integer" takes 2.0, which the jobs' integer options (argparse, range, torch
# shapes) then refuse mid-run: here an integer is an int (bool excluded, as JSON has it apart).
# And a number is finite: YAML's .nan passes every minimum and maximum (each comparison is
# false), and a NaN learning rate or CEM step size would only show as garbage results.
def _is_integer(checker, instance) -> bool:
    return isinstance(instance, int) and not isinstance(instance, bool)


def _is_finite_number(checker, instance) -> bool:
    if isinstance(instance, bool):
        return False
    return isinstance(instance, int) or (isinstance(instance, float) and math.isfinite(instance))


_Validator = jsonschema.validators.extend(
    jsonschema.Draft202012Validator,
    type_checker=jsonschema.Draft202012Validator.TYPE_CHECKER.redefine_many(
        {"integer": _is_integer, "number": _is_finite_number}))


@functools.cache
def _method_entry_validator() -> jsonschema.Draft202012Validator:
    defs = config_schema()["$defs"]
    return _Validator({"$defs": defs, "$ref": "#/$defs/method_entry"})


def validate_config(config: Mapping[str, Any], schema_path: str | Path = DEFAULT_SCHEMA) -> None:
    validator = _Validator(config_schema(schema_path))
    errors = sorted(validator.iter_errors(dict(config)), key=lambda e: (list(e.absolute_path), e.message))
    if errors:
        error = jsonschema.exceptions.best_match(errors)
        more = f" (and {len(errors) - 1} more problem(s))" if len(errors) > 1 else ""
        raise ConfigError(f"invalid config: {_describe(error)}{more}")
    _check_relations(config)


def _describe(error: jsonschema.ValidationError) -> str:
    path = list(error.absolute_path)
    if error.validator == "additionalProperties" and len(path) == 2 and path[0] == "method_table":
        # an option of another kind: name it, and the options this kind takes
        kind = error.instance["kind"]
        option = sorted(set(error.instance) - set(error.schema["properties"]))[0]
        allowed = catalog.KINDS[kind].options
        return (f"config key '{_key(path + [option])}': kind {kind!r} has no option {option!r} "
                f"(its options: {', '.join(allowed) or 'none'})")
    if error.validator == "type" and isinstance(error.instance, float) and not math.isfinite(error.instance):
        return f"config key '{_key(path)}': {error.instance} is not a finite number"
    hint = ""
    if error.validator == "type" and isinstance(error.instance, str) and _looks_numeric(error.instance):
        # YAML 1.1 reads 1e-3 (no dot in the mantissa) as text
        hint = f" (YAML reads {error.instance} as text: write it with a dot, e.g. 1.0e-3)"
    return f"config key '{_key(path)}': {error.message}{hint}"


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _check_relations(config: Mapping[str, Any]) -> None:
    """What the schema cannot say: keys that must agree with each other."""
    for i, method in enumerate(config["methods"]):
        if method not in config["method_table"]:
            raise ConfigError(f"invalid config: config key 'methods.{i}': method {method!r} is not in method_table "
                              f"(known: {', '.join(config['method_table'])})")
        # The report finds the gap's ends and the paper's methods by their entries' names.
        if method == catalog.RANDOM:
            raise ConfigError(f"invalid config: config key 'methods.{i}': {method!r} names the random-action returns "
                              f"that every run set's report places methods against; give the entry another name")
        kind = config["method_table"][method]["kind"]
        if method in catalog.KINDS and kind != method:
            raise ConfigError(f"invalid config: config key 'method_table.{method}.kind': {kind!r}, but the report "
                              f"reads the entry named {method!r} as the {method} method (the gap's ends, the "
                              f"paper's comparisons); give a {kind} variant another name")
        # strict, so that a typo cannot quietly run a method for fewer seeds than meant
        outside = [seed for seed in config["method_table"][method].get("seeds", []) if seed not in config["seeds"]]
        if outside:
            raise ConfigError(f"invalid config: config key 'method_table.{method}.seeds': {outside} not in seeds "
                              f"{config['seeds']}")
    planner, model = config["planner"], config["model"]
    try:
        precision.check_precision_config(planner["precision"], config["device"])
    except ValueError as error:
        raise ConfigError(f"invalid config: {error}") from None
    by_env = planner.get("by_env", {})
    for env in [None, *by_env]:
        # every env's planner as its runs get it; a problem is named where its value was set
        resolved, overrides = planner_of(config, env), by_env.get(env, {})
        prefix = {name: f"planner.by_env.{env}" if name in overrides else "planner" for name in resolved}
        problem = specs.elites_problem(resolved["elites"], resolved["population"],
                                       f"{prefix['population']}.population")
        if problem:
            named = "population" if "population" in overrides and "elites" not in overrides else "elites"
            raise ConfigError(f"invalid config: config key '{prefix[named]}.{named}': {problem}")
        problem = specs.particles_problem(resolved["particles"], model["ensemble_size"])
        if problem:
            raise ConfigError(f"invalid config: config key '{prefix['particles']}.particles': {problem}")
    _check_runs(config)
    _check_settings(config)


def _check_runs(config: Mapping[str, Any]) -> None:
    """Keys that must fit the runs the config asks for: the episodes, the fit's segments, T-MCL's
    warm-up; and at least one run that learns a model (the report needs one)."""
    from hpm import pipeline  # it imports this module

    runs = list(pipeline.runs(config))
    learned = {env for env, method, _ in runs if pipeline.learns_model(config, method)}
    if not learned:
        raise ConfigError(f"invalid config: config key 'methods': no run learns a model in envs {config['envs']} "
                          f"(methods {config['methods']}, each limited by its method_table entry's envs): "
                          f"the evaluation and the report need one")
    embedded = {env for env, method, _ in runs if pipeline.has_embedding(config, method)}
    history, training = config["model"]["history_length"], config["training"]
    for env in config["envs"]:
        length = config["episode_length"][env]
        if env in embedded and history >= length:
            raise ConfigError(f"invalid config: config key 'model.history_length': {history} is not shorter than "
                              f"episode_length.{env} {length} (z is embedded at steps with a full history)")
        if env in learned:
            for i, horizon in enumerate(config["evaluation"]["prediction_horizons"]):
                if horizon > length:
                    raise ConfigError(f"invalid config: config key 'evaluation.prediction_horizons.{i}': {horizon} "
                                      f"exceeds episode_length.{env} {length} (no start has {horizon} steps "
                                      f"left in its episode)")
            if training["segment_length"] > length:
                raise ConfigError(f"invalid config: config key 'training.segment_length': "
                                  f"{training['segment_length']} exceeds episode_length.{env} {length}")
    rows = training["segments_per_trajectory"] * training["segment_length"]
    if rows > training["batch_size"]:
        raise ConfigError(f"invalid config: config key 'training.segments_per_trajectory': "
                          f"{training['segments_per_trajectory']} segments of segment_length "
                          f"{training['segment_length']} are {rows} steps of one trajectory, more than batch_size "
                          f"{training['batch_size']}")
    run_methods = {method for _, method, _ in runs}
    for method in config["methods"]:
        entry = config["method_table"][method]
        if entry["kind"] != "tmcl" or method not in run_methods:
            continue
        warmup = entry.get("warmup_iterations", catalog.method_kind("tmcl").options["warmup_iterations"])
        if warmup >= training["iterations"]:
            where = "" if "warmup_iterations" in entry else " (the default)"
            raise ConfigError(f"invalid config: config key 'method_table.{method}.warmup_iterations': {warmup}{where} "
                              f"is not below training.iterations {training['iterations']}: no fit would train "
                              f"winner-takes-all, T-MCL's assignment of segments to heads")


def _check_settings(config: Mapping[str, Any]) -> None:
    """Each factor list's settings: ids that name one setting each and fit the file names, test
    settings that are unseen (none a training setting), and two or more per split where z is clustered."""
    from hpm import pipeline  # it imports this module
    from hpm.settings import SETTING_ID_PATTERN, setting_id

    for env in config["envs"]:
        ids = {}
        for split in ("train", "test"):
            key = f"settings.factors.{split}"
            ids[split] = {}
            for setting in pipeline.env_settings(config, env, split):
                name = setting_id(setting)
                if not re.fullmatch(SETTING_ID_PATTERN, name):
                    raise ConfigError(f"invalid config: config key '{key}': the setting {setting} of {env} gets the "
                                      f"id {name!r}, which a data file's name cannot hold (factors of 0.0001 "
                                      f"or more give plain decimals)")
                if name in ids[split]:
                    raise ConfigError(f"invalid config: config key '{key}': the settings {ids[split][name]} and "
                                      f"{setting} of {env} both get the id {name!r} (ids keep 6 significant digits)")
                ids[split][name] = setting
        seen = [name for name in ids["test"] if name in ids["train"]]
        if seen:
            raise ConfigError(f"invalid config: config key 'settings.factors.test': {env}'s test setting(s) "
                              f"{', '.join(seen)} are also training settings; the test split is the unseen settings")
    embedded = {env for env, method, _ in pipeline.runs(config) if pipeline.has_embedding(config, method)}
    for env in sorted(embedded):
        for split in ("train", "test"):
            count = len(pipeline.env_settings(config, env, split))
            if count < 2:
                raise ConfigError(f"invalid config: config key 'settings.factors.{split}': {env} gets {count} "
                                  f"{split} setting(s); clustering z by setting (Table 3) needs two or more "
                                  f"(with one, k-means scores 1 whatever z is)")


def planner_of(config: Mapping[str, Any], env: str | None) -> dict[str, Any]:
    """The planner keys that `env`'s runs get: `planner` with its `by_env` entry for `env`
    applied (None: the planner as written, without any env's entry)."""
    planner = dict(config["planner"])
    overrides = planner.pop("by_env", {})
    return {**planner, **(overrides.get(env, {}) if env is not None else {})}


class _UniqueKeyLoader(yaml.SafeLoader):
    """yaml's safe loader, refusing a mapping that holds a key twice (PyYAML keeps the last one
    silently, so an overlay with `seeds:` twice would run the second list alone)."""


def _unique_key_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False):
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *anchor`: its keys may be overridden here
            continue
        key = loader.construct_object(key_node, deep=True)
        line = key_node.start_mark.line + 1
        if key in seen:
            raise ConfigError(f"line {line}: key {key!r} again (first at line {seen[key]}); YAML would keep only "
                              f"the last")
        seen[key] = line
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_key_mapping)


def read_config_file(path: str | Path) -> dict[str, Any]:
    """A config file's keys (empty for an empty file); one that is not a mapping of keys, or that
    holds a key twice in a mapping, is an error naming the file."""
    try:
        with open(path) as handle:
            loaded = yaml.load(handle, Loader=_UniqueKeyLoader)
    except ConfigError as error:
        raise ConfigError(f"invalid config: {path}: {error}") from None
    if loaded is None:  # an empty file
        return {}
    if not isinstance(loaded, Mapping):
        raise ConfigError(f"invalid config: {path}: holds a {type(loaded).__name__}, not a mapping of config keys")
    return loaded


def check_config_files(paths) -> None:
    """What Snakemake's own reading of its config files lets through (a key twice), checked for
    each of them (workflow.configfiles) before the merged config is validated."""
    for path in paths:
        read_config_file(path)


def load_config(*paths: str | Path) -> dict[str, Any]:
    """config.yaml and overlays deep-merged in order (as snakemake --configfile does), validated."""
    merged: dict[str, Any] = {}
    for path in paths:
        _deep_merge(merged, read_config_file(path))
    validate_config(merged)
    return merged


def _deep_merge(into: dict, overlay: Mapping) -> None:
    for key, value in overlay.items():
        if isinstance(value, Mapping) and isinstance(into.get(key), dict):
            _deep_merge(into[key], value)
        else:
            into[key] = value
