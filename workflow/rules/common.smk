# Config validation and the target lists every rule file shares.
import sys

from hpm.config import validate_config
from hpm.settings import combine_factors, setting_id
import hpm.envs

validate_config(config, workflow.source_path("../schemas/config.schema.yaml"))

SPLITS = ("train", "test")
PYTHON = sys.executable  # the interpreter running snakemake, so jobs see the same packages


wildcard_constraints:
    env="|".join(hpm.envs.ENV_NAMES),
    split="|".join(SPLITS),
    setting="[a-z]+[0-9.]+(_[a-z]+[0-9.]+)*",
    seed=r"\d+",


def settings_of(env, split):
    """The settings of one env in one split, as the config defines them."""
    factors = config["settings"]["factors"][split]
    return combine_factors(hpm.envs.parameters(env), factors, config["settings"]["combine"])


def data_path(env, split, setting):
    return f"results/data/{env}/{split}/{setting_id(setting)}.npz"


def collected_data(envs=None, splits=SPLITS):
    return [
        data_path(env, split, setting)
        for env in (envs or config["envs"])
        for split in splits
        for setting in settings_of(env, split)
    ]
