"""hpm.catalog agrees with the env and method classes and the schema, and the workflow parses
without torch, MuJoCo or gymnasium (what keeps every cluster job's two parses short)."""

import os
import sys

import yaml

from hpm import catalog, envs
from hpm.methods import METHOD_KINDS
from workflow_runs import REPO, snakemake


def test_method_classes_take_their_traits_and_options_from_the_catalog():
    assert set(METHOD_KINDS) == set(catalog.METHOD_KINDS)
    for kind, cls in METHOD_KINDS.items():
        declared = catalog.METHOD_KINDS[kind]
        assert (cls.learns_model, cls.has_embedding, cls.defaults) == (
            declared.learns_model, declared.has_embedding, declared.options), kind
    assert not METHOD_KINDS["true_dynamics"].learns_model
    assert METHOD_KINDS["ria"].defaults["backward_weight"] == 0.5  # RIA builds on CaDM's options


def test_env_classes_take_their_parameters_from_the_catalog():
    assert envs.ENV_NAMES == catalog.ENV_NAMES == tuple(envs.ENVS)
    for name, cls in envs.ENVS.items():
        assert cls.parameters == catalog.ENV_PARAMETERS[name]
        assert hasattr(cls, "true_step") == (name in catalog.TORCH_SIMULATED_ENVS), name


def test_schema_enumerates_the_catalog():
    schema = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())
    assert schema["properties"]["envs"]["items"]["enum"] == list(catalog.ENV_NAMES)
    entry = schema["properties"]["method_table"]["additionalProperties"]["properties"]
    assert entry["kind"]["enum"] == list(catalog.METHOD_KINDS)


def test_workflow_parses_and_plans_without_torch(tmp_path):
    """A dry run of the whole smoke preset with torch, mujoco and gymnasium made unimportable."""
    blockers = tmp_path / "blockers"
    blockers.mkdir()
    for module in ("torch", "mujoco", "gymnasium"):
        (blockers / f"{module}.py").write_text(f"raise ImportError('the workflow parse imported {module}')\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(blockers), *sys.path])}
    result = snakemake(tmp_path / "run", "-n", "-j2", "all", env=env)
    assert "222" in result.stdout  # every job of the smoke preset was planned
