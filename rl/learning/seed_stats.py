"""Statistics over seeds: a learning result is a distribution, so a figure is reported as its
median with the interquartile range and a bootstrap interval, and two models are compared by a
rank test that assumes nothing of the shape."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import stats

__all__ = ["BOOTSTRAP", "bootstrap_median", "describe", "mann_whitney"]

BOOTSTRAP = 10_000
"""Resamples of the bootstrap intervals (seeded, so a table repeats)."""


def describe(values: Sequence[float], level: float = 0.95) -> dict[str, float]:
    """Median, interquartile range and a percentile-bootstrap `level` interval of the median
    of the finite `values` (NaN where there are none), and how many there were."""
    data = np.asarray([v for v in values if np.isfinite(v)], dtype=float)
    if data.size == 0:
        nan = float("nan")
        return {"median": nan, "q25": nan, "q75": nan, "ci_low": nan, "ci_high": nan, "n": 0}
    low, high = bootstrap_median(data[None, :], level)
    q25, median, q75 = np.percentile(data, [25, 50, 75])
    return {
        "median": float(median),
        "q25": float(q25),
        "q75": float(q75),
        "ci_low": float(low[0]),
        "ci_high": float(high[0]),
        "n": int(data.size),
    }


def bootstrap_median(
    samples: np.ndarray, level: float = 0.95, resamples: int = BOOTSTRAP
) -> tuple[np.ndarray, np.ndarray]:
    """Percentile-bootstrap interval of the median of each row of `samples` (rows: quantities,
    columns: seeds), resampling the seeds with one seeded generator."""
    rng = np.random.default_rng(0)
    n = samples.shape[1]
    picks = rng.integers(0, n, size=(resamples, n))
    medians = np.median(samples[:, picks], axis=2)  # (rows, resamples)
    tail = (1.0 - level) / 2.0
    return np.quantile(medians, tail, axis=1), np.quantile(medians, 1.0 - tail, axis=1)


def mann_whitney(a: Sequence[float], b: Sequence[float], nan_as: float) -> float:
    """Two-sided Mann-Whitney U p-value of two samples, NaNs (seeds that never walked) counted
    as `nan_as`; NaN when either sample is empty or both are constant and equal."""
    x = np.nan_to_num(np.asarray(a, dtype=float), nan=nan_as)
    y = np.nan_to_num(np.asarray(b, dtype=float), nan=nan_as)
    if x.size == 0 or y.size == 0 or (np.ptp(np.concatenate((x, y))) == 0.0):
        return float("nan")
    return float(stats.mannwhitneyu(x, y, alternative="two-sided").pvalue)
