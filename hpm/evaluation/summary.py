"""What `hpm summary` reads beside the report's returns table: the random-action returns and
the stage times.

Random actions' returns come from the collect stage's held-out and test episodes (uniform
random actions in the training and the test settings); the methods' from their returns.csv
files. The per-method summary itself, with the gap each method closes, is the report's
(hpm.report.tables.returns_table), so both say the same.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hpm import artifacts
from hpm.data.episodes import Episodes
from hpm.pipeline import RANDOM_RETURN_SPLITS
from hpm.settings import SPLIT_FACTORS, setting_id


def random_action_returns(files) -> pd.DataFrame:
    """One row per episode of random-action data, under the returns' split of its settings
    (held-out data: the training settings, split "train")."""
    rows = []
    for data in files:
        for episode in np.unique(data.episode):
            rows.append({"env": data.env, "method": "random", "seed": 0, "split": SPLIT_FACTORS[data.split],
                         "setting": setting_id(data.setting), "episode": int(episode),
                         "return": float(data.rewards[data.episode == episode].sum())})
    return pd.DataFrame(rows)


def load_results(results_dir: str | Path, env: str) -> pd.DataFrame:
    """Every returns.csv of an env plus the random-action returns of its held-out and test data."""
    results_dir = Path(results_dir)
    tables = [pd.read_csv(p) for p in sorted(results_dir.glob(artifacts.pattern(artifacts.RETURNS, env=env)))]
    files = [Episodes.load(p) for split in RANDOM_RETURN_SPLITS for p in
             sorted(results_dir.glob(artifacts.pattern(artifacts.DATA, env=env, split=split)))]
    if not tables or not files:
        raise FileNotFoundError(f"no returns.csv or test data for {env!r} under {results_dir}")
    return pd.concat(tables + [random_action_returns(files)], ignore_index=True)


def _benchmark_seconds(path: Path) -> float:
    """Wall seconds of one job from its Snakemake benchmark TSV."""
    return float(pd.read_csv(path, sep="\t")["s"].iloc[0])


def stage_times(results_dir: str | Path, env: str) -> pd.DataFrame:
    """Per stage: jobs, total and mean wall seconds, from Snakemake's benchmark files of an env."""
    rows, benchmarks_dir = [], Path(results_dir, artifacts.pattern(artifacts.BENCHMARKS))
    for path in sorted(Path(results_dir).glob(artifacts.pattern(artifacts.benchmark("*", f"{env}/**/*")))):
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
