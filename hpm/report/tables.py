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
from hpm.report.stats import bootstrap_statistic_ci, iqm, mean_and_ci

METRICS = ("ari", "ami", "v_measure")  # the paper's Table 3
HOLDS, FAILS, INCONCLUSIVE, NOT_RUN = "holds", "does not hold", "inconclusive", "not run"
RANDOM = "random"  # the returns of uniform random actions (the collect stage's episodes)
GAP_ENDS = (RANDOM, "true_dynamics")  # a learned agent's return is placed between these two
# A comparison of two methods is a verdict only with this many seeds each, and for returns only
# where both closed at least LEARNING_FLOOR of the gap (IQM over settings): below it a method did
# not learn the task, and its order against another is noise (docs/results.md, "How a claim is judged").
MIN_SEEDS = 3
LEARNING_FLOOR = 0.25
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
    columns = ["env", "method", "split", "seeds"] + [f"{m}{suffix}" for m in SCORE_COLUMNS if m in scores
                                                     for suffix in ("", "_ci_low", "_ci_high")]
    return pd.DataFrame(rows, columns=columns)


def no_scores() -> pd.DataFrame:
    """The clustering scores of a run set without a learned z (no method has an embedding)."""
    return pd.DataFrame(columns=["env", "method", "seed", "split", *SCORE_COLUMNS])


def _check_split(split: str) -> None:
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r} (known: {', '.join(SPLITS)})")


def returns_by_setting(returns: pd.DataFrame) -> pd.DataFrame:
    """Per (env, method, split, setting): mean return over seeds (each seed's mean over episodes), CI."""
    per_seed = returns.groupby(["env", "method", "seed", "split", "setting"], as_index=False)["return"].mean()
    return _over_seeds(per_seed, ["env", "method", "split", "setting"], "return")


def _seed_by_setting(part: pd.DataFrame) -> pd.DataFrame:
    """Seeds x settings: each seed's mean return per setting (over its episodes)."""
    return part.groupby(["seed", "setting"])["return"].mean().unstack("setting")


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
    where a method other than random actions has returns in it."""
    rows = []
    splits = sorted(set(returns.loc[returns["method"] != RANDOM, "split"]), key=lambda s: (s != "test", s))
    for (env, split), part in returns[returns["split"].isin(splits)].groupby(["env", "split"], sort=True):
        tables = {method: _seed_by_setting(runs) for method, runs in part.groupby("method", sort=True)}
        ends = [iqm(tables[m].mean(axis=0)) if m in tables else np.nan for m in GAP_ENDS]
        gap = _gap_statistic(*ends) if np.all(np.isfinite(ends)) and ends[1] > ends[0] else None
        for method, per_seed in tables.items():
            row = {"env": env, "method": method, "split": split, **mean_and_ci(np.nanmean(per_seed, axis=1))}
            row["seeds"] = row.pop("n")
            row.update(iqm=iqm(per_seed.mean(axis=0)), settings=per_seed.shape[1])
            if gap is None:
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


def _bounds(row: pd.Series, metric: str) -> tuple[float, float, float]:
    """A row's value and 95% interval: a returns row's mean ("mean", "ci_low", "ci_high") or a
    clustering row's score (metric, metric_ci_low, metric_ci_high)."""
    prefix = "" if metric == "mean" else f"{metric}_"
    return tuple(float(row.get(key, np.nan)) for key in (metric, f"{prefix}ci_low", f"{prefix}ci_high"))


def _interval(row: pd.Series, metric: str, digits: int = 3) -> str:
    value, low, high = _bounds(row, metric)
    return f"{value:.{digits}f}" + (f" [{low:.{digits}f}, {high:.{digits}f}]" if np.isfinite(low) else "")


def _judge(better: pd.Series, other: pd.Series, metric: str, learned: bool) -> tuple[str, str]:
    """Whether `better` beats `other` in `metric`, with the reason: inconclusive where either ran
    fewer than MIN_SEEDS seeds, where (`learned`: for returns) either closed less than
    LEARNING_FLOOR of the gap or the gap is unknown, or where the 95% intervals overlap; holds
    where `better`'s interval lies above `other`'s, does not hold where it lies below."""
    for row in (better, other):
        if row["seeds"] < MIN_SEEDS:
            return INCONCLUSIVE, f"{row.name[-1]} ran {row['seeds']} seed(s), fewer than {MIN_SEEDS}"
    if learned:
        for row in (better, other):
            if not np.isfinite(row["gap_closed"]):
                return INCONCLUSIVE, (f"learning not checked: no returns of random actions and true_dynamics "
                                      f"to place {row.name[-1]} between")
            if row["gap_closed"] < LEARNING_FLOOR:
                return INCONCLUSIVE, (f"{row.name[-1]} did not learn the task: closes {row['gap_closed']:.0%} of the "
                                      f"gap, under {LEARNING_FLOOR:.0%}")
    (b, b_low, b_high), (o, o_low, o_high) = _bounds(better, metric), _bounds(other, metric)
    if not np.isfinite([b, b_low, b_high, o, o_low, o_high]).all():
        return INCONCLUSIVE, "no interval"
    if b_low > o_high:
        return HOLDS, "the intervals are apart"
    if b_high < o_low:
        return FAILS, "the intervals are apart"
    return INCONCLUSIVE, "the 95% intervals overlap"


def _combined(verdicts: list[str]) -> str:
    """A claim made of several comparisons: does not hold if one does not, holds if all do."""
    return FAILS if FAILS in verdicts else INCONCLUSIVE if INCONCLUSIVE in verdicts else HOLDS


def _gap_text(row: pd.Series) -> str:
    """A returns row's gap closed as a percentage with its interval ("" without references)."""
    if not np.isfinite(row["gap_closed"]):
        return ""
    interval = f" [{row['gap_ci_low']:.0%}, {row['gap_ci_high']:.0%}]" if np.isfinite(row["gap_ci_low"]) else ""
    return f"{row['gap_closed']:.0%}{interval}"


def _returns_evidence(row: pd.Series) -> str:
    gap = _gap_text(row)
    return f"{row.name[-1]} {_interval(row, 'mean', 1)}" + (f", gap closed {gap}" if gap else "")


def _returns_claim(summary: pd.DataFrame, pairs: list[tuple[str, str, str, str]]) -> tuple[str, str] | None:
    """A returns claim made of comparisons (env, label, better, other): the combined verdict and
    the evidence of each comparison that ran; None if none ran. `summary`: test_returns(...)
    indexed by (env, method)."""
    verdicts, texts, missing = [], [], []
    for env, label, better, other in pairs:
        if (env, better) not in summary.index or (env, other) not in summary.index:
            missing.append(f"{env} {label}".strip())
            continue
        verdict, reason = _judge(summary.loc[(env, better)], summary.loc[(env, other)], "mean", learned=True)
        verdicts.append(verdict)
        texts.append(f"{env}{' ' + label if label else ''}: {_returns_evidence(summary.loc[(env, better)])} vs "
                     f"{_returns_evidence(summary.loc[(env, other)])}: {verdict} ({reason})")
    if not verdicts:
        return None
    return _combined(verdicts), "; ".join(texts) + (f"; not run: {', '.join(missing)}" if missing else "")


def claims(returns: pd.DataFrame, clustering: pd.DataFrame, ablations: Mapping[str, Mapping[str, str]]) -> pd.DataFrame:
    """Each of the paper's claims with a verdict (hpm.report.paper.CLAIMS): holds, does not hold,
    inconclusive (_judge) or not run (a method or env the claim needs has no results).
    `returns`: returns_table(...); `ablations`: Figure 5's variants, hpm.pipeline.ablation_variants."""
    rows = []
    summary = test_returns(returns).set_index(["env", "method"])

    def add(claim, verdict, evidence):
        rows.append({"claim": claim, "statement": paper.CLAIMS[claim], "verdict": verdict, "evidence": evidence})

    # 1. HPM above RIA in returns, ant and halfcheetah
    result = _returns_claim(summary, [(env, "", "hpm", "ria") for env in paper.CLAIM_ENVS["hpm_beats_ria_returns"]])
    add("hpm_beats_ria_returns", *(result or (NOT_RUN, "no hpm and ria returns for ant or halfcheetah")))

    # 2. HPM clusters best, per env with all four methods, on the split the paper scored
    split = clustering[clustering["split"] == TABLE3_SPLIT].set_index(["env", "method"])
    envs = sorted({env for env, _ in split.index})
    complete = [env for env in envs if all((env, m) in split.index for m in paper.TABLE3_METHODS)]
    if not complete:
        add("hpm_clusters_best", NOT_RUN, "no env has clustering results for all of tmcl, cadm, ria, hpm")
    else:
        verdicts, texts = [], []
        for env in complete:
            hpm, baselines = split.loc[(env, "hpm")], [split.loc[(env, b)] for b in paper.BASELINES]
            judged = [_judge(hpm, b, "ari", learned=False) for b in baselines]  # against each, not only the best
            verdicts += [verdict for verdict, _ in judged]
            best = max(baselines, key=lambda r: r["ari"] if np.isfinite(r["ari"]) else -np.inf)
            reasons = sorted({f"{verdict} against {b.name[1]} ({reason})"
                              for b, (verdict, reason) in zip(baselines, judged, strict=True)})
            texts.append(f"{env}: ARI hpm {_interval(hpm, 'ari')}, best baseline {best.name[1]} "
                         f"{_interval(best, 'ari')}; {', '.join(reasons)}")
        add("hpm_clusters_best", _combined(verdicts), "; ".join(texts))

    # 3. k > 1 above k = 1 (pendulum); hpm is k = 3
    k_methods = {int(k): name for k, name in ablations["top_k"].items()}
    pairs = [(env, f"k={k} vs k=1", k_methods[k], k_methods[1]) for env in paper.CLAIM_ENVS["k_above_1_beats_k1"]
             for k in sorted(k_methods) if k > 1 and 1 in k_methods]
    result = _returns_claim(summary, pairs)
    add("k_above_1_beats_k1", *(result or (NOT_RUN, "pendulum needs hpm with k = 1 and at least one k > 1")))

    # 4. CDE above Euclidean
    cde, euclidean = (ablations["similarity"].get(value) for value in ("cde", "euclidean"))
    result = cde and euclidean and _returns_claim(
        summary, [(env, "", cde, euclidean) for env in paper.CLAIM_ENVS["cde_beats_euclidean"]])
    add("cde_beats_euclidean", *(result or (NOT_RUN, "no hpm returns with cde and with euclidean similarity "
                                                     "for pendulum or halfcheetah")))
    return pd.DataFrame(rows)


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
    shown["gap_closed"] = [_gap_text(row) for _, row in table.iterrows()]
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


def write_all_tables(returns: pd.DataFrame, prediction: pd.DataFrame, scores: pd.DataFrame,
                     ablations: Mapping[str, Mapping[str, str]],
                     out_dir: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Writes every table; returns the returns and prediction summaries, which the figures plot."""
    out_dir = Path(out_dir)
    clustering = clustering_table(scores)
    summary = returns_table(returns)
    prediction_summary = prediction_table(prediction)
    write_table(clustering, out_dir, "clustering", clustering_markdown(clustering))
    write_table(summary, out_dir, "returns", returns_markdown(summary))
    write_table(returns_by_setting(returns), out_dir, "returns_by_setting")
    write_table(prediction_summary, out_dir, "prediction")
    comparison = paper_vs_measured(clustering)
    write_table(comparison, out_dir, "paper_vs_measured", paper_vs_measured_markdown(comparison))
    write_table(table3_layout(comparison), out_dir, "table3")
    write_table(claims(summary, clustering, ablations), out_dir, "claims")
    return summary, prediction_summary
