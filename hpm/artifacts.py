"""Where every artifact lives (docs/artifacts.md): the path templates, in Snakemake's wildcard
syntax, that the rules declare as outputs, hpm.pipeline fills in for the targets, and the
report and the summaries read back; and the report's list of tables and figures.

No torch: Snakemake imports this while it parses the workflow.
"""

from __future__ import annotations

import re
from pathlib import Path

RESULTS = "results"
# What names one job's files below each stage's folder.
SETTING_KEY = "{env}/{split}/{setting}"  # collect: one env, split and setting
RUN_KEY = "{env}/{method}/seed{seed}"  # train and evaluation: one run

DATA = f"{RESULTS}/data/{SETTING_KEY}.npz"
RUN_DIR = f"{RESULTS}/runs/{RUN_KEY}"
# A training run's files in its run directory (hpm.training.loop writes them there).
MODEL_FILE, TRAINING_LOG_FILE, CHECKPOINT_FILE = "model.pt", "log.csv", "checkpoint/last.pt"
MODEL = f"{RUN_DIR}/{MODEL_FILE}"
TRAINING_LOG = f"{RUN_DIR}/{TRAINING_LOG_FILE}"
EVAL_DIR = f"{RESULTS}/eval/{RUN_KEY}"
RETURNS = f"{EVAL_DIR}/returns.csv"
# The returns of uniform random actions in an env's held-out and test data (the gap's lower end).
RANDOM_RETURNS = f"{RESULTS}/eval/{{env}}/random_actions.csv"
PREDICTION = f"{EVAL_DIR}/prediction.csv"
EMBEDDINGS = f"{EVAL_DIR}/embeddings.csv"
CLUSTERING = f"{EVAL_DIR}/clustering.csv"
PCA = f"{EVAL_DIR}/pca.csv"
TABLES = f"{RESULTS}/tables"
FIGURES = f"{RESULTS}/figures"
REPORT_LOG = f"{RESULTS}/logs/report.log"
BENCHMARKS = f"{RESULTS}/benchmarks"  # Snakemake's benchmark files, per stage
REPORT_BENCHMARK = f"{BENCHMARKS}/report.tsv"

# The report's tables (results/tables/<name>.<format>), in the report's order, and the formats
# each is written in (shown.csv: the .md's rounded cells, which the HTML report's landing page
# embeds); every table has a caption workflow/report/table_<name>.rst.
REPORT_TABLES: dict[str, tuple[str, ...]] = {
    "clustering": ("csv", "md", "tex"),
    "returns": ("csv", "md", "tex"),
    "paper_vs_measured": ("csv", "md", "shown.csv", "tex"),
    "table3": ("csv", "md", "tex"),
    "returns_by_setting": ("csv", "md"),
    "prediction": ("csv", "md"),
    "claims": ("csv", "md", "shown.csv"),
}
# The report's figures other than the PCA figure of each env (results/figures/<name>.<format>),
# and their formats: the first is the one Snakemake's HTML report shows.
REPORT_FIGURES = ("returns", "ablations", "prediction", "learning_curves")
FIGURE_FORMATS = ("png", "pdf")


def pca_figure(env: str) -> str:
    return f"pca_{env}"


def report_figures(envs) -> dict[str, str]:
    """Every figure's name -> its caption (workflow/report/<caption>.rst): one PCA figure per env
    given (Figure 3), then the rest."""
    return {pca_figure(env): "pca" for env in envs} | {name: name for name in REPORT_FIGURES}


def job_log(stage: str, key: str) -> str:
    """A job's log: results/logs/<stage>/<key>.log."""
    return f"{RESULTS}/logs/{stage}/{key}.log"


def benchmark(stage: str, key: str) -> str:
    """A job's Snakemake benchmark file: results/benchmarks/<stage>/<key>.tsv."""
    return f"{BENCHMARKS}/{stage}/{key}.tsv"


def fill(template: str, **wildcards) -> str:
    return template.format(**wildcards)


def pattern(template: str, **wildcards) -> str:
    """A glob pattern of the template's files relative to results/, with the given wildcards
    fixed and the others matching anything."""
    names = re.findall(r"{(\w+)}", template)
    filled = template.format(**{name: wildcards.get(name, "*") for name in names})
    return filled.removeprefix(f"{RESULTS}/")


def parse(template: str, path: str | Path) -> dict[str, str]:
    """The wildcards of a path made from `template` (the path may sit below another folder)."""
    regex = re.escape(template.removeprefix(f"{RESULTS}/"))
    regex = re.sub(r"\\{(\w+)\\}", r"(?P<\1>[^/]+)", regex)
    match = re.search(f"(?:^|/){regex}$", str(path))
    if match is None:
        raise ValueError(f"{path}: not a {template} path")
    return match.groupdict()
