"""Interruption, bad input and determinism of the whole workflow, on a slice of the smoke preset
(pendulum and swimmer, a few methods), compared byte for byte with the full smoke run."""

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from workflow_runs import metric_bytes, slice_configs, snakemake, snakemake_command, subset

pytestmark = pytest.mark.pipeline


# The simulator planner, HPM and TMCL's heads.
PENDULUM = ("true_dynamics", "hpm", "tmcl")


def outputs(workdir: Path) -> dict[str, int]:
    """Every file under results/ with its modification time in ns."""
    return {str(p.relative_to(workdir)): p.stat().st_mtime_ns for p in (workdir / "results").rglob("*") if p.is_file()}


def test_killed_workflow_resumes_and_one_job_at_a_time_gives_the_same_bytes(smoke_run, tmp_path):
    """SIGKILL the whole snakemake process group while a training job is between checkpoints;
    every file left looks complete only if it is, the rerun keeps every finished output, resumes
    the killed training from its checkpoint, and ends with the uninterrupted run's bytes.
    Both runs go one job at a time (-j1) and the smoke run two (-j2), so the same comparison is
    the determinism check across -j1 and -j2 (one slice run serves both: CI's time)."""
    configs = slice_configs(tmp_path, envs=["pendulum"], methods=list(PENDULUM))
    process = subprocess.Popen(snakemake_command(tmp_path, "-j1", "all", configfiles=configs),
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    runs = tmp_path / "results" / "runs" / "pendulum"

    def mid_training():
        return [d for d in runs.glob("*/seed0")
                if (d / "checkpoint" / "last.pt").exists() and not (d / "model.pt").exists()]

    deadline = time.monotonic() + 300
    while not mid_training() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    interrupted = mid_training()
    assert interrupted, "the workflow ended before a training job could be interrupted"
    before = outputs(tmp_path)
    # Atomic writes: a file a job left under its own name is complete, even when its job died;
    # what a write cut short leaves is hidden and named as a temporary (.<stem>.<random>.tmp<suffix>).
    for path in before:
        name = Path(path).name
        assert name.startswith(".") == (".tmp" in name), path
    before = {p: t for p, t in before.items() if not Path(p).name.startswith(".")}

    snakemake(tmp_path, "--unlock", configfiles=configs)  # a hard kill leaves the lock behind
    snakemake(tmp_path, "-j1", "all", configfiles=configs)
    after = outputs(tmp_path)
    kept = {p: t for p, t in before.items() if not p.startswith("results/logs/") and "/checkpoint/" not in p}
    assert {p: after[p] for p in kept} == kept  # finished outputs are kept, not redone
    for run_dir in interrupted:
        log = tmp_path / "results" / "logs" / "train" / "pendulum" / f"{run_dir.parent.name}" / "seed0.log"
        assert "resuming from iteration 1" in log.read_text()
    produced = metric_bytes(tmp_path)
    assert len(produced) == 3 + 2 + 2 * 3  # returns x3, prediction x2, and embeddings + clustering + pca x2
    assert produced == subset(metric_bytes(smoke_run), produced)
    assert [p for p in after if Path(p).name.startswith(".")] == []  # the rerun's writes removed any leftover


def test_corrupt_data_file_fails_only_the_jobs_that_read_it(smoke_run, tmp_path):
    """A damaged data file: its readers fail with an error that names it, every other job runs,
    and nothing already computed is deleted."""
    configs = slice_configs(tmp_path, envs=["pendulum", "swimmer"], methods=["vanilla"])
    snakemake(tmp_path, "-j2", "all", "--until", "collect", configfiles=configs)
    damaged = tmp_path / "results" / "data" / "swimmer" / "train" / "mass1.25_damping1.25.npz"
    damaged.write_bytes(damaged.read_bytes()[:200])
    before = outputs(tmp_path)
    result = snakemake(tmp_path, "-j2", "all", configfiles=configs, check=False)
    assert result.returncode != 0
    log = (tmp_path / "results" / "logs" / "train" / "swimmer" / "vanilla" / "seed0.log").read_text()
    assert "data file results/data/swimmer/train/mass1.25_damping1.25.npz is unreadable" in log
    assert not (tmp_path / "results" / "runs" / "swimmer" / "vanilla" / "seed0" / "model.pt").exists()
    after = outputs(tmp_path)
    assert {p: after.get(p) for p in before} == before  # every earlier file is still there, untouched
    produced = metric_bytes(tmp_path)
    assert set(produced) == {"results/eval/pendulum/vanilla/seed0/returns.csv",
                             "results/eval/pendulum/vanilla/seed0/prediction.csv"}
    assert produced == subset(metric_bytes(smoke_run), produced)
