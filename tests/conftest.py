import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def repo() -> Path:
    return REPO


def pytest_configure(config):
    # Snakemake subprocesses must use this interpreter and its packages.
    config.python = sys.executable
