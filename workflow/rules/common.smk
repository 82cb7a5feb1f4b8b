# Config validation and the target lists every rule file shares; the logic is in hpm.pipeline.
# Nothing here imports torch (hpm.catalog, hpm.specs): every cluster job parses this twice.
import os
import shlex
import sys

from hpm import artifacts
from hpm.catalog import ENV_NAMES, METHOD_NAME_PATTERN
from hpm.config import check_config_files, validate_config
from hpm.settings import SETTING_ID_PATTERN
import hpm.pipeline as pipeline

check_config_files(workflow.configfiles)
validate_config(config, workflow.source_path("../schemas/config.schema.yaml"))

# Rules call the `hpm` command (hpm.cli) installed beside the interpreter running Snakemake, so jobs
# see the same packages; the prefix puts that folder first on each job's PATH.
shell.prefix(f"set -euo pipefail; PATH={shlex.quote(os.path.dirname(sys.executable))}:$PATH; ")
METHODS_WITH_MODEL = [m for m in config["method_table"] if pipeline.learns_model(config, m)]


wildcard_constraints:
    env="|".join(ENV_NAMES),
    split="|".join(pipeline.DATA_SPLITS),
    setting=SETTING_ID_PATTERN,
    method=METHOD_NAME_PATTERN,
    seed=r"\d+",


def model_fingerprint(wildcards):
    """The training config's fingerprint that an evaluation job checks the model file against."""
    return pipeline.train_fingerprint(config, wildcards.env, wildcards.method, int(wildcards.seed))


REPORT_FIGURES = artifacts.report_figures(pipeline.embedded_envs(config))  # name -> caption
