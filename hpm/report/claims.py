"""The paper's claims (hpm.report.paper.CLAIMS), each judged from the report's tables: holds or
does not hold only where two methods' 95% intervals are apart, with enough seeds, and (for
returns) where both learned the task (docs/results.md, "How a claim is judged").
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from hpm.report import paper, tables

HOLDS, FAILS, INCONCLUSIVE, NOT_RUN = "holds", "does not hold", "inconclusive", "not run"
# A comparison of two methods is a verdict only with this many seeds each, and for returns only
# where both closed at least LEARNING_FLOOR of the gap (IQM over settings): below it a method did
# not learn the task, and its order against another is noise.
MIN_SEEDS = 3
LEARNING_FLOOR = 0.25


def _bounds(row: pd.Series, metric: str) -> tuple[float, float, float]:
    """A row's value and 95% interval: a returns row's mean ("mean", "ci_low", "ci_high") or a
    clustering row's score (metric, metric_ci_low, metric_ci_high)."""
    prefix = "" if metric == "mean" else f"{metric}_"
    return tuple(float(row.get(key, np.nan)) for key in (metric, f"{prefix}ci_low", f"{prefix}ci_high"))


def _interval(row: pd.Series, metric: str, digits: int = 3) -> str:
    value, low, high = _bounds(row, metric)
    return f"{value:.{digits}f}" + (f" [{low:.{digits}f}, {high:.{digits}f}]" if np.isfinite(low) else "")


MISSING_ENDS = "no returns of random actions and true_dynamics to place {method} between"
NO_GAP = "true_dynamics' returns are not above random actions', so there is no gap to place {method} in"


def _judge(better: pd.Series, other: pd.Series, metric: str, learned: bool,
           no_gap: str = MISSING_ENDS) -> tuple[str, str]:
    """Whether `better` beats `other` in `metric`, with the reason: inconclusive where either ran
    fewer than MIN_SEEDS seeds, where (`learned`: for returns) either closed less than
    LEARNING_FLOOR of the gap or the gap is unknown (`no_gap` says why), or where the 95%
    intervals overlap; holds where `better`'s interval lies above `other`'s, does not hold where
    it lies below."""
    for row in (better, other):
        if row["seeds"] < MIN_SEEDS:
            return INCONCLUSIVE, f"{row.name[-1]} ran {row['seeds']} seed(s), fewer than {MIN_SEEDS}"
    if learned:
        for row in (better, other):
            if not np.isfinite(row["gap_closed"]):
                return INCONCLUSIVE, "learning not checked: " + no_gap.format(method=row.name[-1])
            if row["gap_closed"] < LEARNING_FLOOR:
                gap = _percent(row["gap_closed"], below=LEARNING_FLOOR)
                return INCONCLUSIVE, (f"{row.name[-1]} did not learn the task: closes {gap} of the gap, "
                                      f"under {LEARNING_FLOOR:.0%}")
    (b, b_low, b_high), (o, o_low, o_high) = _bounds(better, metric), _bounds(other, metric)
    if not np.isfinite([b, b_low, b_high, o, o_low, o_high]).all():
        return INCONCLUSIVE, "no interval"
    if b_low > o_high:
        return HOLDS, "the intervals are apart"
    if b_high < o_low:
        return FAILS, "the intervals are apart"
    return INCONCLUSIVE, "the 95% intervals overlap"


def _combined(verdicts: list[str], complete: bool = True) -> str:
    """A claim made of several comparisons: does not hold if one does not, holds if all do and
    (`complete`) every comparison it names ran: one that holds where it ran says nothing of the
    envs or methods it was not run in."""
    if FAILS in verdicts:
        return FAILS
    return HOLDS if complete and verdicts and INCONCLUSIVE not in verdicts else INCONCLUSIVE


def _percent(fraction: float, below: float) -> str:
    """A gap closed under `below`, to a tenth of a percent, rounded down: 0.2496 reads 24.9%, never
    the floor's 25% that the tables' whole percents round it to (the inner rounding keeps 0.29,
    stored as 0.28999..., at 29.0%; what still reads as `below` reads a tenth under it)."""
    tenths = min(np.floor(round(fraction * 1000, 6)), round(below * 1000) - 1)
    return f"{tenths / 10 + 0.0:.1f}%"  # + 0.0: no "-0.0%"


def _returns_evidence(row: pd.Series) -> str:
    gap = tables.gap_text(row)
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
        ends = [summary.loc[(env, end), "iqm"] if (env, end) in summary.index else np.nan for end in tables.GAP_ENDS]
        no_gap = NO_GAP if np.isfinite(ends).all() and not tables.gap_opens(*ends) else MISSING_ENDS
        verdict, reason = _judge(summary.loc[(env, better)], summary.loc[(env, other)], "mean", learned=True,
                                 no_gap=no_gap)
        verdicts.append(verdict)
        texts.append(f"{env}{' ' + label if label else ''}: {_returns_evidence(summary.loc[(env, better)])} vs "
                     f"{_returns_evidence(summary.loc[(env, other)])}: {verdict} ({reason})")
    if not verdicts:
        return None
    return _combined(verdicts, not missing), "; ".join(texts) + (f"; not run: {', '.join(missing)}" if missing else "")


def claims(returns: pd.DataFrame, clustering: pd.DataFrame, ablations: Mapping[str, Mapping[str, str]]) -> pd.DataFrame:
    """Each of the paper's claims with a verdict (hpm.report.paper.CLAIMS): holds, does not hold,
    inconclusive (_judge; also where the comparisons that ran hold but one the claim names did
    not run) or not run (none of its comparisons has results).
    `returns`: returns_table(...); `ablations`: Figure 5's variants, hpm.pipeline.ablation_variants."""
    rows = []
    summary = tables.test_returns(returns).set_index(["env", "method"])

    def add(claim, verdict, evidence):
        rows.append({"claim": claim, "statement": paper.CLAIMS[claim], "verdict": verdict, "evidence": evidence})

    # 1. HPM above RIA in returns, ant and halfcheetah
    better, other = paper.CLAIM_METHODS["hpm_beats_ria_returns"]
    result = _returns_claim(summary, [(env, "", better, other) for env in paper.CLAIM_ENVS["hpm_beats_ria_returns"]])
    add("hpm_beats_ria_returns", *(result or (NOT_RUN, "no hpm and ria returns for ant or halfcheetah")))

    # 2. HPM above each of the three baselines in returns, ant, halfcheetah and pendulum
    result = _returns_claim(summary, [(env, f"against {baseline}", "hpm", baseline)
                                      for env in paper.CLAIM_ENVS["hpm_beats_baselines_returns"]
                                      for baseline in paper.BASELINES])
    add("hpm_beats_baselines_returns",
        *(result or (NOT_RUN, "no hpm returns beside a baseline's for ant, halfcheetah or pendulum")))

    # 3. HPM clusters best, per env with all four methods, on the split the paper scored
    split = clustering[clustering["split"] == paper.TABLE3_SPLIT].set_index(["env", "method"])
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
        # an env with some of the four but not all is a comparison not run; one with none of them
        # (vanilla's or oracle's z alone) is not part of the claim
        partial = [f"{env} (no {', '.join(m for m in paper.TABLE3_METHODS if (env, m) not in split.index)})"
                   for env in envs if env not in complete
                   and any((env, m) in split.index for m in paper.TABLE3_METHODS)]
        add("hpm_clusters_best", _combined(verdicts, not partial),
            "; ".join(texts) + (f"; not run: {', '.join(partial)}" if partial else ""))

    # 4. k > 1 above k = 1 (pendulum), for each k of Figure 5 (hpm is k = 3); a k without a variant
    # in this config is a comparison not run
    k_methods = {int(k): name for k, name in ablations["top_k"].items()}
    pairs = [(env, f"k={k} vs k=1", k_methods.get(k, f"hpm with k = {k}"), k_methods[1])
             for env in paper.CLAIM_ENVS["k_above_1_beats_k1"] for k in paper.FIGURE5_TOP_K
             if k > 1 and 1 in k_methods]
    result = _returns_claim(summary, pairs)
    add("k_above_1_beats_k1", *(result or (NOT_RUN, "pendulum needs hpm with k = 1 and at least one k > 1")))

    # 5. CDE above Euclidean
    cde, euclidean = (ablations["similarity"].get(value) for value in ("cde", "euclidean"))
    result = cde and euclidean and _returns_claim(
        summary, [(env, "", cde, euclidean) for env in paper.CLAIM_ENVS["cde_beats_euclidean"]])
    add("cde_beats_euclidean", *(result or (NOT_RUN, "no hpm returns with cde and with euclidean similarity "
                                                     "for pendulum or halfcheetah")))
    return pd.DataFrame(rows)
