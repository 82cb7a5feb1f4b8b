"""Statistics over seeds and settings, reproducible: a seeded bootstrap (scipy) for
confidence intervals, and the interquartile mean beside the mean (docs/reliability.md, "Known traps": rliable
draws from numpy's global RNG, so it is not used)."""

from __future__ import annotations

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
RESAMPLES = 2000


def bootstrap_ci(values, seed: int = 0) -> tuple[float, float]:
    """95% percentile-bootstrap interval of the mean; (nan, nan) for fewer than two values,
    the value itself when all values are equal. The same values and seed give the same interval."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if len(values) < 2:
        return float("nan"), float("nan")
    if np.ptp(values) == 0:
        return float(values[0]), float(values[0])
    result = stats.bootstrap((values,), np.mean, n_resamples=RESAMPLES, confidence_level=CONFIDENCE,
                             method="percentile", rng=np.random.default_rng(seed))
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def iqm(values) -> float:
    """Interquartile mean: the mean of the middle 50% (scipy's 25% trimmed mean)."""
    values = np.asarray(values, dtype=float)
    return float(stats.trim_mean(values, 0.25)) if len(values) else float("nan")


def mean_and_ci(values, seed: int = 0) -> dict[str, float]:
    low, high = bootstrap_ci(values, seed)
    return {"mean": float(np.mean(values)) if len(values) else float("nan"), "ci_low": low, "ci_high": high,
            "n": int(len(values))}
