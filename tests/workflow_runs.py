"""Running the Snakemake pipeline from tests: the CLI in a subprocess, outputs in a temporary
directory (Snakemake 8 dropped its Python API)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parent.parent
SMOKE = REPO / "workflow" / "presets" / "smoke.yaml"
# What a run computes, as opposed to how long it took: compared byte for byte between runs.
METRIC_FILES = ("returns.csv", "prediction.csv", "embeddings.csv", "clustering.csv", "pca.csv")


def snakemake_command(workdir, *args, configfiles=(SMOKE,)) -> list[str]:
    # --configfile takes every word after it: it goes last, so that a target never reads as a config file
    return [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "--directory", str(workdir),
            *args, "--configfile", *map(str, configfiles)]


def snakemake(workdir, *args, check=True, configfiles=(SMOKE,), env=None):
    result = subprocess.run(snakemake_command(workdir, *args, configfiles=configfiles), capture_output=True,
                            text=True, env=env)
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stdout}\n{result.stderr}")
    return result


def slice_configs(folder: Path, **overlay) -> tuple[Path, Path]:
    """The smoke preset with an overlay (e.g. envs=[...], methods=[...]) written into `folder`."""
    path = Path(folder) / "slice.yaml"
    path.write_text(yaml.safe_dump(overlay))
    return SMOKE, path


def subset(metrics: dict[str, bytes], produced: dict[str, bytes]) -> dict[str, bytes]:
    """The entries of `metrics` (a full run's) at the paths a smaller run produced."""
    return {path: metrics[path] for path in produced}


def metric_bytes(workdir) -> dict[str, bytes]:
    """Every evaluation metric file of a run, by path relative to the run's directory."""
    root = Path(workdir)
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted((root / "results" / "eval").rglob("*"))
            if p.name in METRIC_FILES}
