import os
from pathlib import Path

import pytest
from workflow_runs import REPO, snakemake


@pytest.fixture
def repo():
    return REPO


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory):
    """`snakemake -j2 all` on the smoke preset, once per test session (pipeline, robustness and Slurm tests).
    HPM_SMOKE_RUN=<folder of a finished smoke run> reuses one while iterating on a test (never in CI)."""
    if os.environ.get("HPM_SMOKE_RUN"):
        return Path(os.environ["HPM_SMOKE_RUN"])
    workdir = tmp_path_factory.mktemp("smoke")
    snakemake(workdir, "-j2", "all")
    return workdir
