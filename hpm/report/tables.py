"""The paper's tables from the evaluation CSVs: clustering (Table 3), returns, prediction
errors, the paper beside the measurements, and the paper's claims with verdicts.

Every interval is a 95% seeded bootstrap over seeds (hpm.report.stats); a seed's figure is
first averaged over its episodes (and, for aggregates, over settings).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from hpm import artifacts
from hpm.evaluation.clustering import SCORE_COLUMNS, SPLITS
from hpm.io import atomic_path
from hpm.report import paper
from hpm.report.stats import iqm, mean_and_ci

METRICS = ("ari", "ami", "v_measure")  # the paper's Table 3
HOLDS, FAILS, INCONCLUSIVE, NOT_RUN = "holds", "does not hold", "inconclusive", "not run"
# held-out episodes of the training settings: the split the paper's numbers fit (docs/results.md)
TABLE3_SPLIT = "train"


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
        row = {"env": env, "method": method, "split": split, "seeds": len(part)}
        for metric in (c for c in SCORE_COLUMNS if c in part):
            stats = mean_and_ci(part[metric].to_numpy())
            row.update({metric: stats["mean"], f"{metric}_ci_low": stats["ci_low"],
                        f"{metric}_ci_high": stats["ci_high"]})
        rows.append(row)
    return pd.DataFrame(rows)


def _check_split(split: str) -> None:
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r} (known: {', '.join(SPLITS)})")


def returns_by_setting(returns: pd.DataFrame) -> pd.DataFrame:
    """Per (env, method, split, setting): mean return over seeds (each seed's mean over episodes), CI."""
    per_seed = returns.groupby(["env", "method", "seed", "split", "setting"], as_index=False)["return"].mean()
    return _over_seeds(per_seed, ["env", "method", "split", "setting"], "return")


def returns_table(returns: pd.DataFrame, split: str = "test") -> pd.DataFrame:
    """Per (env, method) over the split's settings: the mean and the interquartile mean across
    settings (of the seed-mean per setting), and the mean's 95% CI over seeds."""
    part = returns[returns["split"] == split]
    per_setting = part.groupby(["env", "method", "setting"])["return"].mean()
    per_seed = part.groupby(["env", "method", "seed"], as_index=False)["return"].mean()
    table = _over_seeds(per_seed, ["env", "method"], "return").rename(columns={"n": "seeds"})
    aggregates = per_setting.groupby(["env", "method"]).agg(iqm=iqm, settings="count").reset_index()
    return table.merge(aggregates, on=["env", "method"])


def prediction_table(prediction: pd.DataFrame) -> pd.DataFrame:
    """Per (env, method, split, horizon): normalised MSE (mean over settings per seed), CI over seeds."""
    per_seed = prediction.groupby(["env", "method", "seed", "split", "horizon"],
                                  as_index=False)["mse_normalized"].mean()
    return _over_seeds(per_seed, ["env", "method", "split", "horizon"], "mse_normalized").rename(columns={"n": "seeds"})


def paper_vs_measured(clustering: pd.DataFrame, split: str = TABLE3_SPLIT) -> pd.DataFrame:
    """The paper's Table 3 beside the measured means on `split` (with their 95% CI) and the
    difference; the other split and the per-episode scores of `split` beside them."""
    _check_split(split)
    other = next(s for s in SPLITS if s != split)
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


def _mean_return(returns: pd.DataFrame, env: str, method: str) -> float | None:
    row = returns[(returns["env"] == env) & (returns["method"] == method)]
    return float(row["mean"].iloc[0]) if len(row) else None


def _returns_comparison(returns: pd.DataFrame, better: str, worse: str, envs: tuple[str, ...],
                        describe) -> tuple[str, str] | None:
    """Whether `better`'s mean test return beats `worse`'s in every env of `envs` that has both,
    with the evidence (describe(env, better_value, worse_value) per env); None if none has both."""
    found = {env: (_mean_return(returns, env, better), _mean_return(returns, env, worse)) for env in envs}
    done = {env: v for env, v in found.items() if None not in v}
    if not done:
        return None
    text = "; ".join(describe(env, b, w) for env, (b, w) in done.items())
    missing = sorted(set(found) - set(done))
    verdict = HOLDS if all(b > w for b, w in done.values()) else FAILS
    return verdict, text + (f"; not run: {', '.join(missing)}" if missing else "")


def claims(returns: pd.DataFrame, clustering: pd.DataFrame, ablations: Mapping[str, Mapping[str, str]]) -> pd.DataFrame:
    """Each of the paper's claims with a verdict from the measured means (hpm.report.paper.CLAIMS):
    holds, does not hold, or not run (a method or env the claim needs has no results).
    `ablations`: Figure 5's variants, hpm.pipeline.ablation_variants."""
    rows = []

    def add(claim, verdict, evidence):
        rows.append({"claim": claim, "statement": paper.CLAIMS[claim], "verdict": verdict, "evidence": evidence})

    # 1. HPM above RIA in returns, ant and halfcheetah
    result = _returns_comparison(returns, "hpm", "ria", ("ant", "halfcheetah"), lambda env, h, r: (
        f"{env}: hpm {h:.1f} vs ria {r:.1f} ({(h - r) / abs(r):+.0%} of RIA's magnitude)"))
    add("hpm_beats_ria_returns", *(result or (NOT_RUN, "no hpm and ria returns for ant or halfcheetah")))

    # 2. HPM clusters best, per env with all four methods, on the split the paper scored, with intervals
    split = clustering[clustering["split"] == TABLE3_SPLIT].set_index(["env", "method"])
    envs = sorted({env for env, _ in split.index})
    complete = [env for env in envs if all((env, m) in split.index for m in paper.TABLE3_METHODS)]
    if not complete:
        add("hpm_clusters_best", NOT_RUN, "no env has clustering results for all of tmcl, cadm, ria, hpm")
    else:
        verdicts, texts = [], []
        for env in complete:
            hpm, baselines = split.loc[(env, "hpm")], [split.loc[(env, b)] for b in paper.BASELINES]
            verdicts += [_interval_verdict(hpm, b, "ari") for b in baselines]  # against each, not only the best
            best = max(baselines, key=lambda r: r["ari"] if np.isfinite(r["ari"]) else -np.inf)
            texts.append(f"{env}: ARI hpm {_interval(hpm, 'ari')}, best baseline {best.name[1]} "
                         f"{_interval(best, 'ari')}")
        verdict = FAILS if FAILS in verdicts else INCONCLUSIVE if INCONCLUSIVE in verdicts else HOLDS
        add("hpm_clusters_best", verdict, "; ".join(texts))

    # 3. k > 1 above k = 1 (pendulum); hpm is k = 3
    k_methods = {int(k): name for k, name in ablations["top_k"].items()}
    values = {k: _mean_return(returns, "pendulum", m) for k, m in k_methods.items()}
    values = {k: v for k, v in values.items() if v is not None}
    if 1 not in values or len(values) < 2:
        add("k_above_1_beats_k1", NOT_RUN, "pendulum needs hpm with k = 1 and at least one k > 1")
    else:
        text = ", ".join(f"k={k}: {v:.1f}" for k, v in sorted(values.items()))
        add("k_above_1_beats_k1", HOLDS if all(v > values[1] for k, v in values.items() if k > 1) else FAILS, text)

    # 4. CDE above Euclidean
    cde, euclidean = (ablations["similarity"].get(value) for value in ("cde", "euclidean"))
    result = cde and euclidean and _returns_comparison(returns, cde, euclidean, ("pendulum", "halfcheetah"),
                                                       lambda env, c, e: f"{env}: cde {c:.1f} vs euclidean {e:.1f}")
    add("cde_beats_euclidean", *(result or (NOT_RUN, "no hpm returns with cde and with euclidean similarity "
                                                     "for pendulum or halfcheetah")))
    return pd.DataFrame(rows)


def _interval(row: pd.Series, metric: str) -> str:
    low, high = row.get(f"{metric}_ci_low", np.nan), row.get(f"{metric}_ci_high", np.nan)
    return f"{row[metric]:.3f}" + (f" [{low:.3f}, {high:.3f}]" if np.isfinite(low) else "")


def _interval_verdict(better: pd.Series, other: pd.Series, metric: str) -> str:
    """holds: `better`'s mean is higher and the 95% intervals do not overlap; inconclusive: higher
    but overlapping (or no intervals), or a mean is missing; does not hold: not higher."""
    if not (np.isfinite(better[metric]) and np.isfinite(other[metric])):
        return INCONCLUSIVE
    if not better[metric] > other[metric]:
        return FAILS
    low, high = better.get(f"{metric}_ci_low", np.nan), other.get(f"{metric}_ci_high", np.nan)
    return HOLDS if np.isfinite(low) and np.isfinite(high) and low > high else INCONCLUSIVE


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


def write_table(table: pd.DataFrame, out_dir: Path, name: str, markdown: pd.DataFrame | None = None) -> list[Path]:
    """out_dir/name in the formats artifacts.REPORT_TABLES gives it, each written atomically:
    csv (full precision), md (`markdown` if given) and tex."""
    shown = _zero_noise(table if markdown is None else markdown)
    writers = {
        "csv": lambda path: table.to_csv(path, index=False),
        "md": lambda path: Path(path).write_text(shown.to_markdown(index=False, floatfmt=".4g") + "\n"),
        "tex": lambda path: Path(path).write_text(shown.to_latex(index=False, float_format="%.3f", escape=True)),
    }
    written = []
    for ext in artifacts.REPORT_TABLES[name]:
        path = Path(out_dir) / f"{name}.{ext}"
        with atomic_path(path) as tmp:
            writers[ext](tmp)
        written.append(path)
    return written


def write_all_tables(returns: pd.DataFrame, prediction: pd.DataFrame, scores: pd.DataFrame,
                     ablations: Mapping[str, Mapping[str, str]],
                     out_dir: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Writes every table; returns the returns and prediction summaries, which the figures plot."""
    out_dir = Path(out_dir)
    clustering = clustering_table(scores)
    summary = returns_table(returns)
    prediction_summary = prediction_table(prediction)
    write_table(clustering, out_dir, "clustering", clustering_markdown(clustering))
    write_table(summary, out_dir, "returns")
    write_table(returns_by_setting(returns), out_dir, "returns_by_setting")
    write_table(prediction_summary, out_dir, "prediction")
    comparison = paper_vs_measured(clustering)
    write_table(comparison, out_dir, "paper_vs_measured", paper_vs_measured_markdown(comparison))
    write_table(table3_layout(comparison), out_dir, "table3")
    write_table(claims(summary, clustering, ablations), out_dir, "claims")
    return summary, prediction_summary
