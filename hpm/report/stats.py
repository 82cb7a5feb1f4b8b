"""Statistics over seeds and settings, reproducible: a seeded bootstrap (scipy) for
confidence intervals, and the interquartile mean beside the mean (docs/reliability.md, "Known traps": rliable
draws from numpy's global RNG, so it is not used)."""

from __future__ import annotations

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
RESAMPLES = 2000


def bootstrap_ci(values, seed: int = 0) -> tuple[float, float]:
    """95% percentile-bootstrap interval of the mean; (nan, nan) for fewer than two values or
    where any value is not finite (a diverged rollout has no interval, and one over the other
    values would not contain the mean), the value itself when all values are equal. The same
    values and seed give the same interval."""
    values = np.asarray(values, dtype=float)
    if len(values) < 2 or not np.isfinite(values).all():
        return float("nan"), float("nan")
    if np.ptp(values) == 0:
        return float(values[0]), float(values[0])
    result = stats.bootstrap((values,), np.mean, n_resamples=RESAMPLES, confidence_level=CONFIDENCE,
                             method="percentile", rng=np.random.default_rng(seed))
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def iqm(values, axis: int | None = None):
    """Interquartile mean: the mean of the middle 50% (scipy's 25% trimmed mean); along `axis`
    of an array (an array of IQMs), or of all values (a float)."""
    values = np.asarray(values, dtype=float)
    if axis is not None:
        return stats.trim_mean(values, 0.25, axis=axis)
    return float(stats.trim_mean(values, 0.25)) if len(values) else float("nan")


def bootstrap_statistic_ci(per_seed: np.ndarray, statistic, seed: int = 0) -> tuple[float, float]:
    """95% percentile-bootstrap interval of `statistic` over the rows (seeds) of `per_seed`
    (seeds x settings): whole seeds are resampled, so a statistic across settings (an IQM)
    keeps each seed's settings together. `statistic` maps (..., seeds, settings) to (...), so
    that every resample is computed at once. (nan, nan) for fewer than two seeds."""
    per_seed = np.asarray(per_seed, dtype=float)
    if len(per_seed) < 2:
        return float("nan"), float("nan")
    if (per_seed == per_seed[0]).all():  # every seed alike: scipy's interval would be degenerate
        value = float(statistic(per_seed))
        return value, value
    result = stats.bootstrap((np.arange(len(per_seed)),), lambda index, axis: statistic(per_seed[index.astype(int)]),
                             n_resamples=RESAMPLES, confidence_level=CONFIDENCE, method="percentile",
                             vectorized=True, rng=np.random.default_rng(seed))
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def mean_and_ci(values, seed: int = 0) -> dict[str, float]:
    low, high = bootstrap_ci(values, seed)
    return {"mean": float(np.mean(values)) if len(values) else float("nan"), "ci_low": low, "ci_high": high,
            "n": int(len(values))}
