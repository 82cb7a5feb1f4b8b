"""The paper's tables from the evaluation CSVs: clustering (Table 3), returns, prediction
errors and the paper beside the measurements; their shown (markdown) forms and their files.
The claims' verdicts are hpm.report.claims'.

Every interval is a 95% seeded bootstrap over seeds (hpm.report.stats); a seed's figure is
first averaged over its episodes (and, for aggregates, over settings).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd

from hpm import artifacts, catalog
from hpm.evaluation.clustering import METRICS, SCORE_COLUMNS  # METRICS: the paper's Table 3
from hpm.io import atomic_path
from hpm.report import paper
from hpm.report.stats import bootstrap_statistic_ci, iqm, mean_and_ci
from hpm.settings import EVALUATION_SPLITS

GAP_ENDS = (catalog.RANDOM, "true_dynamics")  # a learned agent's return is placed between these two


def _over_seeds(per_seed: pd.DataFrame, keys: list[str], column: str) -> pd.DataFrame:
    rows = []
    for key, part in per_seed.groupby(keys, sort=True):
        rows.append({**dict(zip(keys, key, strict=True)), **mean_and_ci(part[column].to_numpy())})
    return pd.DataFrame(rows, columns=keys + ["mean", "ci_low", "ci_high", "n"])


def clustering_table(scores: pd.DataFrame) -> pd.DataFrame:
    """Per (env, method, split): each score's mean and 95% CI over seeds (the scores the
    clustering stage wrote: SCORE_COLUMNS, or the paper's three of an older run)."""
    rows = []
    for (env, method, split), part in scores.groupby(["env", "method", "split"], sort=True):
        per_seed = part.groupby("seed").mean(numeric_only=True)  # a seed scored twice counts once
        row = {"env": env, "method": method, "split": split, "seeds": len(per_seed)}
        for metric in (c for c in SCORE_COLUMNS if c in part):
            stats = mean_and_ci(per_seed[metric].to_numpy())
            row.update({metric: stats["mean"], f"{metric}_ci_low": stats["ci_low"],
                        f"{metric}_ci_high": stats["ci_high"]})
        rows.append(row)
    columns = ["env", "method", "split", "seeds"] + [f"{m}{suffix}" for m in SCORE_COLUMNS if m in scores
                                                     for suffix in ("", "_ci_low", "_ci_high")]
    return pd.DataFrame(rows, columns=columns)


def no_scores() -> pd.DataFrame:
    """The clustering scores of a run set without a learned z (no method has an embedding)."""
    return pd.DataFrame(columns=["env", "method", "seed", "split", *SCORE_COLUMNS])


def _check_split(split: str) -> None:
    if split not in EVALUATION_SPLITS:
        raise ValueError(f"unknown split {split!r} (known: {', '.join(EVALUATION_SPLITS)})")


def returns_by_setting(returns: pd.DataFrame) -> pd.DataFrame:
    """Per (env, method, split, setting): mean return over seeds (each seed's mean over episodes), CI."""
    per_seed = returns.groupby(["env", "method", "seed", "split", "setting"], as_index=False)["return"].mean()
    return _over_seeds(per_seed, ["env", "method", "split", "setting"], "return")


def _seed_by_setting(part: pd.DataFrame, settings: pd.Index) -> pd.DataFrame:
    """Seeds x settings: each seed's mean return per setting (over its episodes), for the seeds
    with a return in every one of `settings` (the split's): a seed that missed a setting would
    put a different set of settings into its mean and the IQM, so it is not counted."""
    per_seed = part.groupby(["seed", "setting"])["return"].mean().unstack("setting").reindex(columns=settings)
    return per_seed[per_seed.notna().all(axis=1)]


def gap_opens(lower: float, upper: float) -> bool:
    """Whether random actions' and true_dynamics' IQMs (`lower`, `upper`) span a gap a method can
    be placed in: both known, and the second above the first."""
    return bool(np.isfinite([lower, upper]).all() and upper > lower)


def _gap_statistic(lower: float, upper: float):
    """The gap closed by a (seeds x settings) table: (IQM over settings of the mean over seeds
    - lower) / (upper - lower), where lower and upper are random actions' and true_dynamics' IQMs."""
    return lambda per_seed: (iqm(np.nanmean(per_seed, axis=-2), axis=-1) - lower) / (upper - lower)


def returns_table(returns: pd.DataFrame) -> pd.DataFrame:
    """Per (env, method, split) over the split's settings, test first: the mean return (each
    seed's mean over settings and episodes, then over seeds) with its 95% CI over seeds, the
    interquartile mean across settings of the seed-mean per setting, and `gap_closed`: how much
    of the gap from random actions to true_dynamics (same planner) the method's IQM closes,
    with its 95% CI from resampling whole seeds (NaN without both references). A split appears
    where a method other than random actions has returns in it; a seed counts where it has
    returns in every setting of the split (`seeds`: those seeds; `settings`: the split's)."""
    rows = []
    splits = sorted(set(returns.loc[returns["method"] != catalog.RANDOM, "split"]), key=lambda s: (s != "test", s))
    for (env, split), part in returns[returns["split"].isin(splits)].groupby(["env", "split"], sort=True):
        settings = pd.Index(sorted(part["setting"].unique()), name="setting")
        tables = {method: _seed_by_setting(runs, settings) for method, runs in part.groupby("method", sort=True)}
        for method, per_seed in tables.items():
            if per_seed.empty:  # not one seed to count: the settings disagree, not a seed that missed one
                runs = part[part["method"] == method]
                lacking = "; ".join(f"seed {seed} lacks {', '.join(settings.difference(rows['setting']))}"
                                    for seed, rows in runs.groupby("seed", sort=True))
                raise ValueError(f"returns of {method} in {env}/{split}: no seed has returns in every setting there "
                                 f"({', '.join(settings)}): {lacking}; returns of runs with different setting lists "
                                 f"are not one table")
        ends = [iqm(tables[m].mean(axis=0)) if m in tables else np.nan for m in GAP_ENDS]
        gap = _gap_statistic(*ends) if gap_opens(*ends) else None
        for method, per_seed in tables.items():
            row = {"env": env, "method": method, "split": split, **mean_and_ci(per_seed.mean(axis=1).to_numpy())}
            row["seeds"] = row.pop("n")
            row.update(iqm=iqm(per_seed.mean(axis=0)), settings=per_seed.shape[1])
            if gap is None or per_seed.empty:
                row.update(gap_closed=np.nan, gap_ci_low=np.nan, gap_ci_high=np.nan)
            else:
                low, high = bootstrap_statistic_ci(per_seed.to_numpy(), gap)
                row.update(gap_closed=float(gap(per_seed.to_numpy())), gap_ci_low=low, gap_ci_high=high)
            rows.append(row)
    columns = ["env", "method", "split", "mean", "ci_low", "ci_high", "seeds", "iqm", "settings", "gap_closed",
               "gap_ci_low", "gap_ci_high"]
    order = {s: i for i, s in enumerate(splits)}
    table = pd.DataFrame(rows, columns=columns)
    return table.sort_values(["split", "env", "method"], key=lambda c: c.map(order) if c.name == "split" else c,
                             kind="stable", ignore_index=True)


def test_returns(summary: pd.DataFrame) -> pd.DataFrame:
    """The returns table's rows of the unseen test settings: what the paper's Figure 4 and claims are about."""
    return summary[summary["split"] == "test"]


def prediction_table(prediction: pd.DataFrame) -> pd.DataFrame:
    """Per (env, method, split, horizon): normalised MSE (mean over settings per seed), CI over seeds.
    A setting without a finite error leaves its seed's mean without one (not averaged over the rest)."""
    per_seed = prediction.groupby(["env", "method", "seed", "split", "horizon"],
                                  as_index=False)["mse_normalized"].mean(skipna=False)
    return _over_seeds(per_seed, ["env", "method", "split", "horizon"], "mse_normalized").rename(columns={"n": "seeds"})


def paper_vs_measured(clustering: pd.DataFrame, split: str = paper.TABLE3_SPLIT) -> pd.DataFrame:
    """The paper's Table 3 beside the measured means on `split` (with their 95% CI) and the
    difference; the other split and the per-episode scores of `split` beside them."""
    _check_split(split)
    other = next(s for s in EVALUATION_SPLITS if s != split)
    table = paper.table3()

    def measured(part_split: str, suffix: str = "") -> pd.DataFrame:
        part = clustering[clustering["split"] == part_split]
        rows = [{"env": r["env"], "method": r["method"], "metric": m, "value": r.get(f"{m}{suffix}", np.nan),
                 "low": r.get(f"{m}{suffix}_ci_low", np.nan), "high": r.get(f"{m}{suffix}_ci_high", np.nan)}
                for _, r in part.iterrows() for m in METRICS]
        return pd.DataFrame(rows, columns=["env", "method", "metric", "value", "low", "high"])

    keys = ["env", "method", "metric"]
    main = measured(split).rename(columns={"value": "measured", "low": "ci_low", "high": "ci_high"})
    table = table.merge(main, on=keys, how="left")
    table["difference"] = table["measured"] - table["paper"]
    table = table.merge(measured(split, "_episode")[keys + ["value"]].rename(columns={"value": "per_episode"}),
                        on=keys, how="left")
    table = table.merge(measured(other)[keys + ["value"]].rename(columns={"value": f"{other}_split"}),
                        on=keys, how="left")
    return table.assign(split=split)


def table3_layout(comparison: pd.DataFrame) -> pd.DataFrame:
    """The paper's Table 3 layout: a row per env (the paper's order), a column per (metric,
    method); a cell is 'measured [95% CI] / paper' (or 'not run / paper')."""
    envs = list(dict.fromkeys(paper.table3()["env"]))
    indexed = comparison.set_index(["env", "method", "metric"])
    rows = []
    for env in envs:
        row = {"env": env}
        for metric in METRICS:
            for method in paper.TABLE3_METHODS:
                r = indexed.loc[(env, method, metric)]
                if np.isfinite(r["measured"]):
                    interval = f" [{r['ci_low']:.2f}, {r['ci_high']:.2f}]" if np.isfinite(r["ci_low"]) else ""
                    cell = f"{r['measured']:.3f}{interval}"
                else:
                    cell = "not run"
                row[f"{metric} {method}"] = f"{cell} / {r['paper']:.3f}"
        rows.append(row)
    return pd.DataFrame(rows)


def gap_text(row: pd.Series) -> str:
    """A returns row's gap closed as a percentage with its interval ("" without references)."""
    if not np.isfinite(row["gap_closed"]):
        return ""
    interval = f" [{row['gap_ci_low']:.0%}, {row['gap_ci_high']:.0%}]" if np.isfinite(row["gap_ci_low"]) else ""
    return f"{row['gap_closed']:.0%}{interval}"


def _with_interval(table: pd.DataFrame, value: str, low: str, high: str, digits: int) -> pd.Series:
    table = _zero_noise(table)  # before formatting: -6.7e-16 would print as -0.000

    def cell(row):
        if not np.isfinite(row[low]):
            return f"{row[value]:.{digits}f}"
        return f"{row[value]:.{digits}f} [{row[low]:.{digits}f}, {row[high]:.{digits}f}]"
    return table.apply(cell, axis=1)


def clustering_markdown(table: pd.DataFrame) -> pd.DataFrame:
    shown = table[["env", "method", "split", "seeds"]].copy()
    for metric in (c for c in SCORE_COLUMNS if c in table):
        shown[metric] = _with_interval(table, metric, f"{metric}_ci_low", f"{metric}_ci_high", 3)
    return shown


def returns_markdown(table: pd.DataFrame) -> pd.DataFrame:
    """The returns table with the mean's and the gap's intervals inline."""
    shown = table[["env", "method", "split"]].copy()
    shown["mean"] = _with_interval(table, "mean", "ci_low", "ci_high", 1)
    shown[["seeds", "iqm", "settings"]] = table[["seeds", "iqm", "settings"]]
    shown["gap_closed"] = [gap_text(row) for _, row in table.iterrows()]
    return shown


def paper_vs_measured_markdown(comparison: pd.DataFrame) -> pd.DataFrame:
    """The envs that were measured, the measured value with its interval."""
    shown = comparison[comparison["measured"].notna()].copy()
    shown["measured"] = _with_interval(shown, "measured", "ci_low", "ci_high", 3)
    return shown.drop(columns=["ci_low", "ci_high"])


def load_csvs(paths: Iterable[str | Path]) -> pd.DataFrame:
    tables = [pd.read_csv(p) for p in paths]
    if not tables:
        raise FileNotFoundError("no result files given")
    return pd.concat(tables, ignore_index=True)


def _zero_noise(table: pd.DataFrame, below: float = 1e-12) -> pd.DataFrame:
    """Numbers smaller than `below` in magnitude shown as 0 (an AMI of 6.7e-16 is float noise)."""
    numeric = table.select_dtypes("number").columns
    shown = table.copy()
    shown[numeric] = shown[numeric].mask(shown[numeric].abs() < below, 0.0)
    return shown


MARKDOWN_FLOAT_FORMAT = ".4g"


def _as_text(shown: pd.DataFrame) -> pd.DataFrame:
    """Every number as the .md copy prints it (4 significant digits; NaN left empty)."""
    text = shown.copy()
    for column in text.select_dtypes("number").columns:
        text[column] = [f"{x:{MARKDOWN_FLOAT_FORMAT}}" if np.isfinite(x) else "" for x in text[column]]
    return text


def write_table(table: pd.DataFrame, out_dir: Path, name: str, markdown: pd.DataFrame | None = None) -> list[Path]:
    """out_dir/name in the formats artifacts.REPORT_TABLES gives it, each written atomically:
    csv (full precision), md (`markdown` if given), shown.csv (the md's cells as a CSV, for the
    HTML report's landing page) and tex."""
    shown = _zero_noise(table if markdown is None else markdown)
    writers = {
        "csv": lambda path: table.to_csv(path, index=False),
        "shown.csv": lambda path: _as_text(shown).to_csv(path, index=False),
        "md": lambda path: Path(path).write_text(shown.to_markdown(index=False, floatfmt=MARKDOWN_FLOAT_FORMAT) + "\n"),
        "tex": lambda path: Path(path).write_text(shown.to_latex(index=False, float_format="%.3f", escape=True)),
    }
    written = []
    for ext in artifacts.REPORT_TABLES[name]:
        path = Path(out_dir) / f"{name}.{ext}"
        with atomic_path(path) as tmp:
            writers[ext](tmp)
        written.append(path)
    return written
