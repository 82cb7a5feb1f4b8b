"""A slice of the smoke preset through a real Slurm scheduler: a single-node cluster started on
this machine by .ci/slurm-cluster.sh, and Snakemake's Slurm executor with workflow/profiles/slurm.
The slice (pendulum: true_dynamics and hpm) has every rule, a job with no inputs (true_dynamics'
returns: a Slurm job of its own) and jobs that form a group; its numbers must be the local smoke
run's, file for file.

Smoke jobs last seconds, and each Slurm job starts a Snakemake job step that parses the
workflow before it runs the stage; so the test groups each env's jobs into one Slurm job
(SMALL_JOB_GROUPS, docs/cluster.md), whose jobs then run as job steps one after another.
"""

import re
import subprocess
import time

import pytest
from workflow_runs import REPO, metric_bytes, slice_configs, snakemake, subset

pytestmark = [pytest.mark.pipeline, pytest.mark.slurm]
CLUSTER = REPO / ".ci" / "slurm-cluster.sh"
SLICE = {"envs": ["pendulum"], "methods": ["true_dynamics", "hpm"]}


@pytest.fixture(scope="module")
def slurm_cluster(tmp_path_factory):
    """The cluster's state folder; skipped, with the reason, where Slurm cannot start."""
    state = tmp_path_factory.mktemp("slurm")
    started = subprocess.run(["bash", str(CLUSTER), "start", str(state)], capture_output=True, text=True)
    if started.returncode == 3:
        pytest.skip(f"no single-node Slurm cluster here: {started.stderr.strip()}")
    assert started.returncode == 0, f"slurm-cluster.sh start failed:\n{started.stdout}\n{started.stderr}"
    yield state
    subprocess.run(["bash", str(CLUSTER), "stop", str(state)], check=True)


# One Slurm job (one core) per env runs that env's collect, train and evaluation jobs in turn;
# true_dynamics' returns (no inputs) and the report are Slurm jobs of their own.
SMALL_JOB_GROUPS = ["--groups", *(f"{rule}=env" for rule in
                                  ("collect", "train", "returns", "random_returns", "prediction", "embeddings",
                                   "clustering")),
                    "--cores", "1"]


def completed_slurm_jobs(state, workdir) -> set[str]:
    """Job ids that Slurm's job-completion log records as COMPLETED in `workdir`."""
    log = (state / "jobcomp.log").read_text() if (state / "jobcomp.log").exists() else ""
    return {m.group(1) for m in re.finditer(r"JobId=(\d+) .*?JobState=COMPLETED .*?WorkDir=(\S+)", log)
            if m.group(2) == str(workdir)}


def slurm_job_of_each_log(workdir) -> dict[str, str | None]:
    """Each job's log (results/logs/) -> the Slurm job id its stage reported running in (hpm.cli)."""
    found = {}
    for log in sorted((workdir / "results" / "logs").rglob("*.log")):
        match = re.search(r"^hpm [\w-]+: Slurm job (\d+), step", log.read_text(), re.MULTILINE)
        found[str(log.relative_to(workdir))] = match.group(1) if match else None
    return found


def test_smoke_slice_through_slurm_matches_the_local_run(smoke_run, slurm_cluster, tmp_path, capsys):
    configs = slice_configs(tmp_path, **SLICE)
    dry = snakemake(tmp_path, "-n", "all", configfiles=configs).stdout
    planned = int(re.search(r"^total\s+(\d+)$", dry, re.MULTILINE).group(1))
    started = time.monotonic()
    # Jobs here last seconds: first poll Slurm after 2 s rather than the profile's cluster-friendly 40.
    snakemake(tmp_path, "all", "--profile", str(REPO / "workflow" / "profiles" / "slurm"),
              "--slurm-init-seconds-before-status-checks", "2", *SMALL_JOB_GROUPS, configfiles=configs)
    wall = time.monotonic() - started
    # Every job but `all` (a local rule) ran its stage inside a Slurm job that completed.
    where = slurm_job_of_each_log(tmp_path)
    assert len(where) == planned - 1
    assert [log for log, job in where.items() if job is None] == []
    slurm_jobs = set(where.values())
    assert slurm_jobs <= completed_slurm_jobs(slurm_cluster, tmp_path)
    assert (tmp_path / "results" / "tables" / "claims.csv").exists()
    # The same numbers as the local run, file for file.
    produced = metric_bytes(tmp_path)
    assert len(produced) == 2 + 1 + 3  # returns x2, hpm's prediction, z, clustering and pca
    assert produced == subset(metric_bytes(smoke_run), produced)
    with capsys.disabled():
        print(f"\nsmoke slice through Slurm: {planned} jobs as {len(slurm_jobs)} Slurm jobs in {wall:.0f} s")
