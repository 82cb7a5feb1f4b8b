"""hpm.catalog agrees with the env and method classes and the schema, and the workflow parses
without torch, MuJoCo or gymnasium (what keeps every cluster job's two parses short)."""

import os
import re
import sys

import pytest
import yaml
from workflow_runs import REPO, snakemake

from hpm import catalog, envs
from hpm.config import config_schema, load_config, validate_config
from hpm.device import DEVICE_CHOICES
from hpm.envs.pendulum import PendulumEnv
from hpm.methods import METHOD_CLASSES
from hpm.methods.reference import Oracle
from hpm.precision import PRECISION_CHOICES


def test_every_kind_has_a_class_with_the_catalogs_traits():
    # every kind that plans in a learned model has a class; true_dynamics plans in the simulator, and has none
    assert set(METHOD_CLASSES) == {kind for kind, declared in catalog.KINDS.items() if declared.learns_model}
    assert catalog.KINDS["true_dynamics"].planner == "simulator" and "true_dynamics" not in METHOD_CLASSES
    assert [kind for kind, cls in METHOD_CLASSES.items() if cls.kind != kind] == []
    assert not METHOD_CLASSES["vanilla"].has_embedding
    assert METHOD_CLASSES["ria"].defaults["backward_weight"] == 0.5  # RIA builds on CaDM's options
    with pytest.raises(TypeError):
        METHOD_CLASSES["hpm"].defaults["top_k"] = 5  # shared by every model of the kind: read-only


def test_class_bodies_cannot_contradict_the_catalog():
    with pytest.raises(TypeError, match="come from hpm.catalog"):
        type("Contradicting", (Oracle,), {"kind": "oracle", "has_embedding": False})
    with pytest.raises(TypeError, match="come from hpm.catalog"):
        type("Contradicting", (PendulumEnv,), {"name": "pendulum", "parameters": ("mass",)})
    with pytest.raises(TypeError, match="kind 'oracle' is already Oracle's"):  # a class registers by its kind
        type("Duplicate", (Oracle,), {"kind": "oracle"})
    with pytest.raises(TypeError, match="'true_dynamics' plans in the simulator; it has no class"):
        type("Simulator", (Oracle,), {"kind": "true_dynamics"})


def test_env_classes_take_their_parameters_from_the_catalog():
    assert envs.ENV_NAMES == catalog.ENV_NAMES == tuple(envs.ENVS)
    for name, cls in envs.ENVS.items():
        assert cls.parameters == catalog.ENV_PARAMETERS[name]
        # true_dynamics plans in every env: a torch step, or the MuJoCo simulator batched
        assert (cls.true_step is not None) != hasattr(cls, "simulator_states"), name


def enums(node):
    """Every `enum` list in a schema."""
    if isinstance(node, dict):
        yield from ([node["enum"]] if "enum" in node else [])
        for value in node.values():
            yield from enums(value)
    elif isinstance(node, list):
        for value in node:
            yield from enums(value)


def test_the_schema_file_declares_no_env_kind_or_option_of_its_own():
    schema_file = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())
    assert not [e for e in enums(schema_file) if "pendulum" in e or "hpm" in e]
    assert not {"env_name", "per_env_positive_int", "method_entry"} & set(schema_file["$defs"])


def test_schema_takes_envs_kinds_and_each_kinds_options_from_the_catalog():
    schema = config_schema()
    assert schema["$defs"]["env_name"]["enum"] == list(catalog.ENV_NAMES)
    assert schema["$defs"]["per_env_positive_int"]["required"] == list(catalog.ENV_NAMES)
    entry = schema["$defs"]["method_entry"]
    assert entry["properties"]["kind"]["enum"] == list(catalog.KINDS)
    blocks = {block["if"]["properties"]["kind"]["const"]: block["then"] for block in entry["allOf"]}
    assert list(blocks) == list(catalog.KINDS)
    for kind, block in blocks.items():
        options = set(block["properties"]) - {"kind", *catalog.WORKFLOW_ENTRY_KEYS}
        assert options == set(catalog.KINDS[kind].options), kind
        assert block["additionalProperties"] is False
    # every option has a type, and no type is left without an option
    assert set(catalog.OPTION_TYPES) == {option for kind in catalog.KINDS.values() for option in kind.options}
    assert schema["properties"]["device"]["enum"] == list(DEVICE_CHOICES)  # what resolve_device accepts
    assert schema["properties"]["planner"]["properties"]["precision"]["enum"] == list(PRECISION_CHOICES)


def test_each_kinds_defaults_pass_its_own_option_types():
    config = load_config(REPO / "config.yaml")
    config["method_table"] = {name: {"kind": name, **kind.options} for name, kind in catalog.KINDS.items()}
    config["methods"] = list(catalog.KINDS)
    validate_config(config)


def test_workflow_parses_and_plans_without_torch(tmp_path):
    """A dry run of the whole smoke preset with torch, mujoco and gymnasium made unimportable."""
    blockers = tmp_path / "blockers"
    blockers.mkdir()
    for module in ("torch", "mujoco", "gymnasium"):
        (blockers / f"{module}.py").write_text(f"raise ImportError('the workflow parse imported {module}')\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(blockers), *sys.path])}
    result = snakemake(tmp_path / "run", "-n", "-j2", "all", env=env)
    assert re.search(r"^total\s+153$", result.stdout, re.MULTILINE)  # every job of the smoke preset was planned
