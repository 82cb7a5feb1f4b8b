"""The Snakemake pipeline on the smoke preset, run in a temporary directory."""

import subprocess
import sys

import pytest

from hpm.config import load_config
from hpm.data.episodes import Episodes
from hpm.settings import combine_factors, setting_id
import hpm.envs

pytestmark = pytest.mark.pipeline
REPO = __import__("pathlib").Path(__file__).resolve().parent.parent
SMOKE = REPO / "workflow" / "presets" / "smoke.yaml"


def snakemake(workdir, *args, check=True):
    command = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "--directory", str(workdir),
               "--configfile", str(SMOKE), *args]
    result = subprocess.run(command, capture_output=True, text=True)
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stdout}\n{result.stderr}")
    return result


def expected_data_files():
    config = load_config(REPO / "config.yaml", SMOKE)
    return {
        f"results/data/{env}/{split}/{setting_id(s)}.npz"
        for env in config["envs"]
        for split in ("train", "test")
        for s in combine_factors(hpm.envs.parameters(env), config["settings"]["factors"][split], config["settings"]["combine"])
    }, config


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("smoke")
    snakemake(workdir, "-j2", "all")
    return workdir


def test_dry_run_lists_every_collect_job(tmp_path):
    expected, _ = expected_data_files()
    assert len(expected) == 6 * 2 * 2
    result = snakemake(tmp_path, "--summary")
    listed = {line.split("\t")[0] for line in result.stdout.splitlines()[1:] if line.startswith("results/data/")}
    assert listed == expected
    dry = snakemake(tmp_path, "-n", "all")
    assert f"collect       {len(expected)}" in dry.stdout
    assert not (tmp_path / "results").exists()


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


def test_single_setting_reruns_alone(smoke_run):
    target = "results/data/pendulum/test/mass1.5_length1.5.npz"
    before = Episodes.load(smoke_run / target)
    (smoke_run / target).unlink()
    dry = snakemake(smoke_run, "-n", target)
    assert "collect        1" in dry.stdout
    snakemake(smoke_run, "-j1", target)
    after = Episodes.load(smoke_run / target)
    assert (after.observations == before.observations).all()  # seeded: the same data again


def test_invalid_config_fails_before_any_job(tmp_path):
    result = snakemake(tmp_path, "-j1", "all", "--config", "envs=[pendulum,walker]", check=False)
    assert result.returncode != 0
    assert "config key 'envs.1'" in result.stdout + result.stderr
    assert not (tmp_path / "results").exists()
