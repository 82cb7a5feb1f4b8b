"""What `hpm summary` prints for a person: an env's returns (the methods' returns.csv files and
the random-action returns, artifacts.RANDOM_RETURNS) and its stage times. The per-method table
itself, with the gap each method closes, is the report's (hpm.report.tables.returns_table).
It reads every run's files under the results folder, whatever config made them, where the
report reads only its config's runs: a method or seed left there by another config shows here
and not in the report.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from hpm import artifacts


def load_results(results_dir: str | Path, env: str) -> pd.DataFrame:
    """Every returns.csv of an env and its returns of random actions (artifacts.RANDOM_RETURNS)."""
    results_dir = Path(results_dir)
    tables = [pd.read_csv(p) for p in sorted(results_dir.glob(artifacts.pattern(artifacts.RETURNS, env=env)))]
    random_actions = results_dir / artifacts.pattern(artifacts.RANDOM_RETURNS, env=env)
    if not tables or not random_actions.exists():
        raise FileNotFoundError(f"no returns.csv or {random_actions.name} for {env!r} under {results_dir}")
    return pd.concat(tables + [pd.read_csv(random_actions)], ignore_index=True)


def _benchmark_seconds(path: Path) -> float:
    """Wall seconds of one job from its Snakemake benchmark TSV."""
    return float(pd.read_csv(path, sep="\t")["s"].iloc[0])


def stage_times(results_dir: str | Path, env: str) -> pd.DataFrame:
    """Per stage: jobs, total and mean wall seconds, from Snakemake's benchmark files of an env."""
    rows, benchmarks_dir = [], Path(results_dir, artifacts.pattern(artifacts.BENCHMARKS))
    # a job per run or setting (<stage>/<env>/...), or one for the env (random_returns/<env>.tsv)
    paths = [path for key in (f"{env}/**/*", env)
             for path in Path(results_dir).glob(artifacts.pattern(artifacts.benchmark("*", key)))]
    for path in sorted(paths):
        stage = path.relative_to(benchmarks_dir).parts[0]
        rows.append({"stage": stage, "seconds": _benchmark_seconds(path)})
    if not rows:
        raise FileNotFoundError(f"no benchmark files for {env!r} under {benchmarks_dir}")
    table = pd.DataFrame(rows).groupby("stage")["seconds"].agg(jobs="count", total_s="sum", mean_s="mean")
    return table.reset_index()


def method_times(results_dir: str | Path, env: str, stage: str = "train") -> pd.DataFrame:
    """Per method: jobs, mean and max wall seconds of one stage (default: training), from the
    benchmark files results/benchmarks/{stage}/{env}/{method}/seed{seed}.tsv."""
    benchmarks_dir = Path(results_dir, artifacts.pattern(artifacts.BENCHMARKS))
    rows = [{"method": path.parent.name, "seconds": _benchmark_seconds(path)}
            for path in sorted(Path(results_dir).glob(artifacts.pattern(artifacts.benchmark(stage, artifacts.RUN_KEY),
                                                                          env=env)))]
    if not rows:
        raise FileNotFoundError(f"no {stage} benchmark files for {env!r} under {benchmarks_dir}")
    return pd.DataFrame(rows).groupby("method")["seconds"].agg(seeds="count", mean_s="mean", max_s="max").reset_index()
