# hpm-repro: the HPM paper's experiments, end to end. `snakemake -j2 all` runs the paper's
# protocol (config.yaml); `--configfile workflow/presets/<preset>.yaml` overlays a preset.
import os

from snakemake.utils import min_version

min_version("9.0")


# The defaults sit beside this file, wherever --directory points the outputs.
configfile: os.path.join(workflow.basedir, "config.yaml")


# The HTML report (snakemake --report) opens on the claims and the paper-vs-measured table.
report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/collect.smk"
include: "workflow/rules/train.smk"
include: "workflow/rules/evaluate.smk"
include: "workflow/rules/report.smk"


# `all` only gathers targets: on a cluster it runs in the submitting process.
localrules:
    all,


rule all:
    input:
        pipeline.collected_data(config),
        pipeline.evaluation_targets(config),
        rules.report.output,
