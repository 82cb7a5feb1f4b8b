"""The paper's tables from the evaluation CSVs: clustering (Table 3), returns, prediction
errors, the paper beside the measurements, and the paper's claims with verdicts.

Every interval is a 95% seeded bootstrap over seeds (hpm.report.stats); a seed's figure is
first averaged over its episodes (and, for aggregates, over settings).
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

import numpy as np
import pandas as pd

from hpm.io import atomic_path
from hpm.report import paper
from hpm.report.stats import iqm, mean_and_ci

METRICS = ("ari", "ami", "v_measure")
HOLDS, FAILS, NOT_RUN = "holds", "does not hold", "not run"


def _over_seeds(per_seed: pd.DataFrame, keys: list[str], column: str) -> pd.DataFrame:
    rows = []
    for key, part in per_seed.groupby(keys, sort=True):
        rows.append({**dict(zip(keys, key)), **mean_and_ci(part[column].to_numpy())})
    return pd.DataFrame(rows, columns=keys + ["mean", "ci_low", "ci_high", "n"])


def clustering_table(scores: pd.DataFrame) -> pd.DataFrame:
    """Per (env, method, split): each metric's mean and 95% CI over seeds."""
    rows = []
    for (env, method, split), part in scores.groupby(["env", "method", "split"], sort=True):
        row = {"env": env, "method": method, "split": split, "seeds": len(part)}
        for metric in METRICS:
            stats = mean_and_ci(part[metric].to_numpy())
            row.update({metric: stats["mean"], f"{metric}_ci_low": stats["ci_low"], f"{metric}_ci_high": stats["ci_high"]})
        rows.append(row)
    return pd.DataFrame(rows)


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
    per_seed = prediction.groupby(["env", "method", "seed", "split", "horizon"], as_index=False)["mse_normalized"].mean()
    return _over_seeds(per_seed, ["env", "method", "split", "horizon"], "mse_normalized").rename(columns={"n": "seeds"})


def paper_vs_measured(clustering: pd.DataFrame, split: str = "test") -> pd.DataFrame:
    """The paper's Table 3 beside the measured means (the split's settings) and the difference."""
    measured = clustering[clustering["split"] == split].melt(
        id_vars=["env", "method"], value_vars=list(METRICS), var_name="metric", value_name="measured")
    table = paper.table3().merge(measured, on=["env", "method", "metric"], how="left")
    table["difference"] = table["measured"] - table["paper"]
    return table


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


def claims(returns: pd.DataFrame, clustering: pd.DataFrame) -> pd.DataFrame:
    """Each of the paper's claims with a verdict from the measured means (hpm.report.paper.CLAIMS):
    holds, does not hold, or not run (a method or env the claim needs has no results)."""
    rows = []

    def add(claim, verdict, evidence):
        rows.append({"claim": claim, "statement": paper.CLAIMS[claim], "verdict": verdict, "evidence": evidence})

    # 1. HPM above RIA in returns, ant and halfcheetah
    result = _returns_comparison(returns, "hpm", "ria", ("ant", "halfcheetah"), lambda env, h, r: (
        f"{env}: hpm {h:.1f} vs ria {r:.1f} ({(h - r) / abs(r):+.0%} of RIA's magnitude)"))
    add("hpm_beats_ria_returns", *(result or (NOT_RUN, "no hpm and ria returns for ant or halfcheetah")))

    # 2. HPM clusters best, per env with all four methods
    test = clustering[clustering["split"] == "test"].set_index(["env", "method"])["ari"]
    envs = sorted({env for env, _ in test.index})
    complete = [env for env in envs if all((env, m) in test.index for m in paper.TABLE3_METHODS)]
    if not complete:
        add("hpm_clusters_best", NOT_RUN, "no env has clustering results for all of tmcl, cadm, ria, hpm")
    else:
        beaten = {env: all(test[env, "hpm"] > test[env, b] for b in paper.BASELINES) for env in complete}
        text = "; ".join(f"{env}: ARI hpm {test[env, 'hpm']:.3f}, best baseline "
                         f"{max(test[env, b] for b in paper.BASELINES):.3f}" for env in complete)
        add("hpm_clusters_best", HOLDS if all(beaten.values()) else FAILS, text)

    # 3. k > 1 above k = 1 (pendulum); hpm is k = 3
    k_methods = {1: "hpm_k1", 2: "hpm_k2", 3: "hpm", 4: "hpm_k4", 5: "hpm_k5"}
    values = {k: _mean_return(returns, "pendulum", m) for k, m in k_methods.items()}
    values = {k: v for k, v in values.items() if v is not None}
    if 1 not in values or len(values) < 2:
        add("k_above_1_beats_k1", NOT_RUN, "pendulum needs hpm_k1 and at least one k > 1")
    else:
        text = ", ".join(f"k={k}: {v:.1f}" for k, v in sorted(values.items()))
        add("k_above_1_beats_k1", HOLDS if all(v > values[1] for k, v in values.items() if k > 1) else FAILS, text)

    # 4. CDE above Euclidean
    result = _returns_comparison(returns, "hpm", "hpm_euclidean", ("pendulum", "halfcheetah"), lambda env, c, e: (
        f"{env}: cde {c:.1f} vs euclidean {e:.1f}"))
    add("cde_beats_euclidean", *(result or (NOT_RUN, "no hpm and hpm_euclidean returns for pendulum or halfcheetah")))
    return pd.DataFrame(rows)


def _with_interval(table: pd.DataFrame, value: str, low: str, high: str, digits: int) -> pd.Series:
    def cell(row):
        if not np.isfinite(row[low]):
            return f"{row[value]:.{digits}f}"
        return f"{row[value]:.{digits}f} [{row[low]:.{digits}f}, {row[high]:.{digits}f}]"
    return table.apply(cell, axis=1)


def clustering_markdown(table: pd.DataFrame) -> pd.DataFrame:
    shown = table[["env", "method", "split", "seeds"]].copy()
    for metric in METRICS:
        shown[metric] = _with_interval(table, metric, f"{metric}_ci_low", f"{metric}_ci_high", 3)
    return shown


def load_csvs(paths: Iterable[str | Path]) -> pd.DataFrame:
    tables = [pd.read_csv(p) for p in paths]
    if not tables:
        raise FileNotFoundError("no result files given")
    return pd.concat(tables, ignore_index=True)


def write_table(table: pd.DataFrame, stem: Path, markdown: pd.DataFrame | None = None, latex: bool = False) -> list[Path]:
    """stem.csv (full precision), stem.md (and stem.tex), each written atomically."""
    written = []
    with atomic_path(stem.with_suffix(".csv")) as tmp:
        table.to_csv(tmp, index=False)
    written.append(stem.with_suffix(".csv"))
    shown = table if markdown is None else markdown
    with atomic_path(stem.with_suffix(".md")) as tmp:
        Path(tmp).write_text(shown.to_markdown(index=False, floatfmt=".4g") + "\n")
    written.append(stem.with_suffix(".md"))
    if latex:
        with atomic_path(stem.with_suffix(".tex")) as tmp:
            Path(tmp).write_text(shown.to_latex(index=False, float_format="%.3f"))
        written.append(stem.with_suffix(".tex"))
    return written


def write_all_tables(returns: pd.DataFrame, prediction: pd.DataFrame, scores: pd.DataFrame,
                     out_dir: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Writes every table; returns the returns and prediction summaries, which the figures plot."""
    out_dir = Path(out_dir)
    clustering = clustering_table(scores)
    summary = returns_table(returns)
    prediction_summary = prediction_table(prediction)
    write_table(clustering, out_dir / "clustering", clustering_markdown(clustering), latex=True)
    write_table(summary, out_dir / "returns", latex=True)
    write_table(returns_by_setting(returns), out_dir / "returns_by_setting")
    write_table(prediction_summary, out_dir / "prediction")
    write_table(paper_vs_measured(clustering), out_dir / "paper_vs_measured", latex=True)
    write_table(claims(summary, clustering), out_dir / "claims")
    return summary, prediction_summary
