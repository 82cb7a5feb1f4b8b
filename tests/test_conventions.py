"""The repository's conventions, enforced (docs/architecture.md, "Conventions"): ruff, snakefmt
and Snakemake's own linter find nothing new."""

import re
import subprocess
import sys
from pathlib import Path

from workflow_runs import REPO, snakemake

TOOLS = Path(sys.executable).parent  # ruff and snakefmt come with the locked environment
# No conda channel or container registry is reachable where this project is built and tested,
# so a per-rule environment could not be tested; every rule runs in the locked venv instead.
ACCEPTED_LINTS = {"Specify a conda environment or container for each rule."}


def run(*command):
    return subprocess.run([str(TOOLS / command[0]), *command[1:]], cwd=REPO, capture_output=True, text=True,
                          check=False)


def test_ruff_finds_nothing():
    result = run("ruff", "check", "--no-cache", ".")
    assert result.returncode == 0, result.stdout + result.stderr


def test_snakefmt_would_change_no_workflow_file():
    result = run("snakefmt", "--check", "Snakefile", "workflow")
    assert result.returncode == 0, result.stdout + result.stderr


def test_snakemake_lint_finds_only_the_accepted_finding(tmp_path):
    output = snakemake(tmp_path, "--lint", check=False)
    text = output.stdout + output.stderr
    findings = re.findall(r"^ {4}\* (.+?):$", text, re.MULTILINE)
    assert findings, f"no lint output to check:\n{text}"  # the accepted finding is always there
    assert set(findings) <= ACCEPTED_LINTS, text
