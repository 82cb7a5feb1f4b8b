"""The smoke preset through a real Slurm scheduler: a single-node cluster started on this
machine by .ci/slurm-cluster.sh, and Snakemake's Slurm executor with workflow/profiles/slurm.

CI runs the smoke preset's pendulum slice (every method, 46 jobs): each Slurm job costs about
10 s of start-up on 2 cores (a Snakemake job step, then the stage), so all six envs (221 jobs)
would take CI past its time budget. README: "Slurm" has both wall times.
"""

import re
import subprocess
import time

import pytest

from workflow_runs import REPO, metric_bytes, slice_configs, snakemake, subset

pytestmark = [pytest.mark.pipeline, pytest.mark.slurm]
CLUSTER = REPO / ".ci" / "slurm-cluster.sh"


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


def completed_slurm_jobs(state, workdir) -> list[str]:
    """Job ids that Slurm's job-completion log records as COMPLETED in `workdir`."""
    log = (state / "jobcomp.log").read_text() if (state / "jobcomp.log").exists() else ""
    return [m.group(1) for m in re.finditer(r"JobId=(\d+) .*?JobState=COMPLETED .*?WorkDir=(\S+)", log)
            if m.group(2) == str(workdir)]


def test_smoke_preset_through_slurm_matches_the_local_run(smoke_run, slurm_cluster, tmp_path, capsys):
    configs = slice_configs(tmp_path, envs=["pendulum"])
    dry = snakemake(tmp_path, "-n", "all", configfiles=configs).stdout
    planned = int(re.search(r"^total\s+(\d+)$", dry, re.MULTILINE).group(1))
    started = time.monotonic()
    # Jobs here last seconds: poll Slurm every 2 s rather than the profile's cluster-friendly 40.
    snakemake(tmp_path, "all", "--profile", str(REPO / "workflow" / "profiles" / "slurm"),
              "--slurm-init-seconds-before-status-checks", "2", configfiles=configs)
    wall = time.monotonic() - started
    # Every job but `all` (a local rule) was a Slurm job that completed.
    assert len(completed_slurm_jobs(slurm_cluster, tmp_path)) == planned - 1
    assert (tmp_path / "results" / "tables" / "claims.csv").exists()
    produced = metric_bytes(tmp_path)
    assert len(produced) == 9 + 8 + 7 * 3  # returns; prediction; embeddings, clustering, pca
    assert produced == subset(metric_bytes(smoke_run), produced)  # the same numbers as the local run
    with capsys.disabled():
        print(f"\nsmoke preset through Slurm: {planned} jobs in {wall:.0f} s")
