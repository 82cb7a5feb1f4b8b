"""The Snakemake pipeline on the smoke preset, run in a temporary directory."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from workflow_runs import REPO, SMOKE, slice_configs, snakemake

import hpm.pipeline as pipeline
from hpm import precision
from hpm.config import load_config
from hpm.data.episodes import Episodes
from hpm.evaluation.clustering import SCORE_COLUMNS
from hpm.report import paper

pytestmark = pytest.mark.pipeline


def expected_data_files():
    config = load_config(REPO / "config.yaml", SMOKE)
    return {
        path for env in config["envs"] for split in pipeline.DATA_SPLITS
        for path in pipeline.data_files(config, env, split)
    }, config


def test_dry_run_lists_every_collect_job(tmp_path):
    expected, _ = expected_data_files()
    assert len(expected) == 6 * 3 * 2  # envs x (train, heldout, test) x settings
    result = snakemake(tmp_path, "--summary")
    listed = {line.split("\t")[0] for line in result.stdout.splitlines()[1:] if line.startswith("results/data/")}
    assert listed == expected
    dry = snakemake(tmp_path, "-n", "all")
    assert re.search(rf"^collect\s+{len(expected)}$", dry.stdout, re.MULTILINE)
    # 6 learned methods x 2 envs and 2 x 4 envs train and predict, plus hpm_k1 (pendulum) and
    # hpm_euclidean (pendulum, halfcheetah); true_dynamics plans in all 6 envs; all but vanilla
    # are clustered; the random-action returns are one job per env
    planned = dict(re.findall(r"^(\w+)\s+(\d+)$", dry.stdout, re.MULTILINE))
    assert planned["train"] == planned["prediction"] == "23" and planned["returns"] == "29"
    assert planned["embeddings"] == planned["clustering"] == "17" and planned["random_returns"] == "6"
    assert planned["report"] == "1"
    assert not (tmp_path / "results").exists()


def test_every_call_gets_a_job_rate_limit_that_wakes_the_scheduler_rarely(monkeypatch):
    # Snakemake's own default (100/1s) re-arms a one-second timer per scheduling pass, one chain
    # per finished job: a long local run spends a large share of a core on scheduling passes
    # (docs/performance.md). The workflow profile, which Snakemake loads beside the Slurm profile
    # too, sets ten seconds at the same rate cap; the process waits for its last timers at exit,
    # so the timespan stays short. A command-line value still overrides it.
    from snakemake.cli import parse_args

    monkeypatch.chdir(REPO)
    for extra in ([], ["--profile", "workflow/profiles/slurm"]):
        _, args = parse_args([*extra, "-n", "all"])
        limit = args.max_jobs_per_timespan
        assert 10 <= limit.timespan <= 15, extra
        assert limit.max_jobs / limit.timespan >= 100, extra  # no tighter than Snakemake's default
    _, args = parse_args(["-n", "all", "--max-jobs-per-timespan", "100/1s"])
    assert args.max_jobs_per_timespan.timespan == 1


def test_smoke_run_writes_valid_data(smoke_run):
    expected, config = expected_data_files()
    written = {str(p.relative_to(smoke_run)) for p in (smoke_run / "results" / "data").rglob("*") if p.is_file()}
    assert written == expected  # and no temporary files
    for path in expected:
        data = Episodes.load(smoke_run / path)
        env, split = path.split("/")[2:4]
        assert (data.env, data.split) == (env, split)
        assert data.num_episodes == config["collect"]["episodes_per_setting"][split]
        assert len(data.rewards) == data.num_episodes * config["episode_length"][env]
    assert "Nothing to be done" in snakemake(smoke_run, "-n", "all").stdout


LEARNED = ("vanilla", "oracle", "cadm", "tmcl", "ria", "hpm")
IN_TWO_ENVS = {"oracle", "cadm", "tmcl", "ria"}  # the smoke preset runs these in pendulum and halfcheetah only
VARIANTS = {("pendulum", "hpm_k1"), ("pendulum", "hpm_euclidean"), ("halfcheetah", "hpm_euclidean")}


def learned_runs(config, clustered=False):
    return {(env, m) for env in config["envs"] for m in LEARNED
            if (env in ("pendulum", "halfcheetah") or m not in IN_TWO_ENVS) and not (clustered and m == "vanilla")}


def test_smoke_run_trains_and_evaluates_every_method(smoke_run):
    _, config = expected_data_files()
    returns = pd.concat(pd.read_csv(p) for p in (smoke_run / "results" / "eval").rglob("returns.csv"))
    runs = set(returns.groupby(["env", "method"]).groups)
    learned = learned_runs(config) | VARIANTS
    assert runs == learned | {(env, "true_dynamics") for env in config["envs"]}
    assert (returns.groupby(["env", "method"]).size() == 4).all()  # (2 test + 2 train settings) x 1 episode
    assert returns["return"].notna().all()
    prediction = pd.concat(pd.read_csv(p) for p in (smoke_run / "results" / "eval").rglob("prediction.csv"))
    assert set(prediction.groupby(["env", "method"]).groups) == learned
    assert (prediction.groupby(["env", "method"]).size() == 2 * 2 * 2).all()  # splits x settings x horizons
    assert (prediction["mse"] >= 0).all() and set(prediction["horizon"]) == {1, 5}
    log = pd.read_csv(smoke_run / "results/runs/halfcheetah/oracle/seed0/log.csv")
    assert list(log["iteration"]) == [0, 1] and {"loss_prediction", "train_return", "wall_time_s"} <= set(log.columns)
    log = pd.read_csv(smoke_run / "results/runs/ant/hpm/seed0/log.csv")
    assert {"loss_relation_trajectory", "loss_relation_environment", "loss_relation_z"} <= set(log.columns)


def test_smoke_run_clusters_every_learned_context(smoke_run):
    scores = pd.concat(pd.read_csv(p) for p in (smoke_run / "results" / "eval").rglob("clustering.csv"))
    clustered = {(env, m) for env, m in scores.groupby(["env", "method"]).groups}
    _, config = expected_data_files()
    assert clustered == learned_runs(config, clustered=True) | VARIANTS
    assert set(scores["split"]) == {"heldout", "test"} and (scores["settings"] == 2).all()
    assert list(scores.columns[-len(SCORE_COLUMNS):]) == list(SCORE_COLUMNS)
    assert scores[list(SCORE_COLUMNS)].notna().all().all() and (scores["episodes"] == 4).all()  # 2 settings x 2
    # the oracle's z is the true setting: perfect clusters
    assert (scores.loc[scores["method"] == "oracle", "ari"] == 1.0).all()
    pca = pd.read_csv(smoke_run / "results/eval/pendulum/hpm/seed0/pca.csv")
    assert {"pc1", "pc2", "setting", "split"} <= set(pca.columns) and pca[["pc1", "pc2"]].notna().all().all()


@pytest.mark.skipif(precision.cpu_bfloat16_problem(precision.cpu_flags()) is not None,
                    reason="this CPU has no native bfloat16 (amx_bf16 or avx512_bf16)")
def test_smoke_slice_plans_in_bfloat16(tmp_path):
    """The smoke preset's pendulum HPM run with planner.precision: bfloat16, where the CPU has it."""
    configs = slice_configs(tmp_path, envs=["pendulum"], methods=["hpm"], planner={"precision": "bfloat16"})
    snakemake(tmp_path / "run", "-j2", "all", configfiles=configs)
    returns = pd.read_csv(tmp_path / "run/results/eval/pendulum/hpm/seed0/returns.csv")
    assert set(returns["planner_precision"]) == {"bfloat16"} and returns["return"].notna().all()
    log = pd.read_csv(tmp_path / "run/results/runs/pendulum/hpm/seed0/log.csv")
    assert log["planner_precision"].iloc[-1] == "bfloat16"


def test_single_setting_reruns_alone(smoke_run):
    target = "results/data/pendulum/test/mass1.5_length1.5.npz"
    before = Episodes.load(smoke_run / target)
    (smoke_run / target).unlink()
    dry = snakemake(smoke_run, "-n", target)
    assert "collect        1" in dry.stdout and "returns" not in dry.stdout
    snakemake(smoke_run, "-j1", target)
    after = Episodes.load(smoke_run / target)
    assert (after.observations == before.observations).all()  # seeded: the same data again


def test_invalid_config_fails_before_any_job(tmp_path):
    result = snakemake(tmp_path, "-j1", "all", "--config", "envs=[pendulum,walker]", check=False)
    assert result.returncode != 0
    assert "config key 'envs.1'" in result.stdout + result.stderr
    assert not (tmp_path / "results").exists()
    twice = tmp_path / "twice.yaml"  # Snakemake's own reading keeps the last of two equal keys
    twice.write_text("seeds: [0]\nseeds: [1]\n")
    result = snakemake(tmp_path, "-j1", "all", check=False, configfiles=(SMOKE, twice))
    assert result.returncode != 0
    assert f"{twice}: line 2: key 'seeds' again (first at line 1)" in result.stdout + result.stderr
    assert not (tmp_path / "results").exists()


def test_smoke_run_reports_every_table_and_figure(smoke_run):
    _, config = expected_data_files()
    for name in ("clustering", "returns", "returns_by_setting", "prediction", "paper_vs_measured", "table3", "claims"):
        for suffix in (".csv", ".md"):
            assert (smoke_run / "results" / "tables" / f"{name}{suffix}").stat().st_size > 0
    figures = [f"pca_{env}" for env in config["envs"]] + ["returns", "ablations", "prediction", "learning_curves"]
    for name in figures:
        for suffix in (".png", ".pdf"):
            assert (smoke_run / "results" / "figures" / f"{name}{suffix}").stat().st_size > 1000
    claims = pd.read_csv(smoke_run / "results/tables/claims.csv")
    assert set(claims["verdict"]) <= {"inconclusive", "not run"}  # one seed: never a verdict
    assert list(claims["claim"]) == list(paper.CLAIMS)
    for name in ("claims", "paper_vs_measured"):  # what the landing page embeds: rounded as in the .md copies
        shown = (smoke_run / "results/tables" / f"{name}.shown.csv").read_text()
        assert not re.search(r"\d\.\d{5,}|e-\d\d", shown), name
    snakemake(smoke_run, "--report", "results/report.html")
    html = (smoke_run / "results" / "report.html").read_text(errors="replace")
    assert len(html) > 100_000 and "pca_pendulum.png" in html and "claims.csv" in html
    # The landing page (workflow/report/workflow.rst) shows the claims and the paper-vs-measured table.
    assert "judged on this run" in html and all(claim in html for claim in claims["claim"])
    assert "Problems with" not in html and "System Message" not in html  # docutils read both tables


def run(cwd, *command):
    result = subprocess.run(command, cwd=cwd, capture_output=True, text=True,
                            env={**os.environ, "DVC_NO_ANALYTICS": "1"})
    if result.returncode != 0:
        raise AssertionError(f"{' '.join(command)} failed:\n{result.stdout}\n{result.stderr}")
    return result


def test_dvc_round_trip_restores_results_that_snakemake_accepts(smoke_run, tmp_path):
    """Record and push a run's results, clone, pull: the same bytes, and nothing to recompute."""
    dvc = str(Path(sys.executable).with_name("dvc"))
    project, clone = tmp_path / "project", tmp_path / "clone"
    shutil.copytree(smoke_run / "results", project / "results")
    run(tmp_path, "git", "init", "-q", str(project))
    run(project, dvc, "init", "-q")
    run(project, dvc, "config", "core.analytics", "false")
    run(project, dvc, "remote", "add", "-d", "local", "../dvc-storage")  # beside the repository, as in ours
    run(project, dvc, "add", "-q", "results")  # the record-and-push command of docs/artifacts.md
    run(project, dvc, "push", "-q")
    run(project, "git", "add", "-A")
    run(project, "git", "-c", "user.name=test", "-c", "user.email=test@example.org", "commit", "-q", "-m", "results")
    run(tmp_path, "git", "clone", "-q", str(project), str(clone))
    assert not (clone / "results").exists()
    run(clone, dvc, "pull", "-q")
    original = {p.relative_to(project): p.read_bytes() for p in (project / "results").rglob("*") if p.is_file()}
    restored = {p.relative_to(clone): p.read_bytes() for p in (clone / "results").rglob("*") if p.is_file()}
    assert restored == original
    # DVC does not keep mtimes: --touch marks the restored outputs current, then nothing is to be done
    snakemake(clone, "-j1", "all", "--touch")
    assert "Nothing to be done" in snakemake(clone, "-n", "all").stdout
