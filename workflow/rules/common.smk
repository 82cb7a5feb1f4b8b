# Config validation and the target lists every rule file shares; the logic is in hpm.pipeline.
# Nothing here imports torch (hpm.catalog, hpm.specs): every cluster job parses this twice.
import sys

from hpm.catalog import ENV_NAMES
from hpm.config import validate_config
import hpm.pipeline as pipeline

validate_config(config, workflow.source_path("../schemas/config.schema.yaml"))

PYTHON = sys.executable  # the interpreter running snakemake, so jobs see the same packages
METHODS_WITH_MODEL = [m for m in config["method_table"] if pipeline.learns_model(config, m)]


wildcard_constraints:
    env="|".join(ENV_NAMES),
    split="|".join(pipeline.DATA_SPLITS),
    setting="[a-z]+[0-9.]+(_[a-z]+[0-9.]+)*",
    method="[A-Za-z0-9_-]+",
    seed=r"\d+",


def model_fingerprint(wildcards):
    """The training config's fingerprint that an evaluation job checks the model file against."""
    return pipeline.train_fingerprint(config, wildcards.env, wildcards.method, int(wildcards.seed))


def collected_data():
    return [
        path
        for env in config["envs"]
        for split in pipeline.DATA_SPLITS
        for path in pipeline.data_files(config, env, split)
    ]


def evaluation_outputs():
    outputs = []
    for env, method, seed in pipeline.runs(config):
        outputs.append(f"{pipeline.eval_dir(env, method, seed)}/returns.csv")
        if pipeline.learns_model(config, method):
            outputs.append(f"{pipeline.eval_dir(env, method, seed)}/prediction.csv")
        if pipeline.has_embedding(config, method):
            outputs.append(f"{pipeline.eval_dir(env, method, seed)}/clustering.csv")
    return outputs


def run_outputs(name):
    """One evaluation file (returns.csv, clustering.csv, ...) of every run that has it."""
    return [path for path in evaluation_outputs() + pca_outputs() if path.endswith("/" + name)]


def pca_outputs():
    return [f"{pipeline.eval_dir(env, method, seed)}/pca.csv" for env, method, seed in pipeline.runs(config)
            if pipeline.has_embedding(config, method)]


def training_logs():
    return [f"{pipeline.run_dir(env, method, seed)}/log.csv" for env, method, seed in pipeline.runs(config)
            if pipeline.learns_model(config, method)]


# Tables (results/tables/) and figures (results/figures/) of the report rule, with their captions.
REPORT_TABLES = [(name, ext) for name in ("clustering", "returns", "paper_vs_measured", "table3") for ext in ("csv", "md", "tex")] + [
    (name, ext) for name in ("returns_by_setting", "prediction", "claims") for ext in ("csv", "md")
]


def report_figures():
    return [(f"pca_{env}", "pca") for env in pipeline.embedded_envs(config)] + [
        ("returns", "returns"), ("ablations", "ablations"), ("prediction", "prediction"),
        ("learning_curves", "learning_curves"),
    ]
