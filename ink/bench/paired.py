"""Paired differences with 95% percentile-bootstrap intervals: the one statistic every comparison of
InK prints (``python -m ink.bench continuous`` with several planners, ``python -m replay compare``).

Two planners are compared on the same runs (the same seed, pair and maze), so the spread of the
low level, which dominates a single run's samples, cancels run by run. Both intervals resample the
pairs together; they are seeded, so a report reads the same each time it is printed.
"""

from __future__ import annotations

import math

from typing import Any

import numpy as np


def _resampled_sums(arrays: tuple[np.ndarray, ...], resamples: int, seed: int) -> list[np.ndarray]:
    """Each array's sum over each of ``resamples`` bootstrap draws of the pairs (one index draw for
    all arrays: the pairs stay together). The draws come in blocks of rows, the same numbers as one
    ``(resamples, n)`` draw, so memory stays ~16 MB where that draw took 400 MB for 5,000 pairs."""
    rng = np.random.default_rng(seed)
    n = len(arrays[0])
    block = max(1, (1 << 20) // n)
    out = [np.empty(resamples) for _ in arrays]
    for start in range(0, resamples, block):
        k = min(block, resamples - start)
        idx = rng.integers(0, n, size=(k, n))
        for sums, a in zip(out, arrays):
            sums[start:start + k] = a[idx].sum(axis=1)
    return out


def bootstrap_mean(values: np.ndarray, resamples: int = 10_000, seed: int = 0) -> tuple[float, float]:
    """A 95% percentile-bootstrap interval for the mean of ``values``."""
    (sums,) = _resampled_sums((values,), resamples, seed)
    means = sums / len(values)
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def bootstrap_ratio(cand: np.ndarray, rec: np.ndarray, resamples: int = 10_000, seed: int = 0) -> tuple[float, float]:
    """A 95% bootstrap interval for sum(cand) / sum(rec) - 1, resampling the pairs together."""
    c, r = _resampled_sums((cand, rec), resamples, seed)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = c / r - 1.0
    ratios = ratios[np.isfinite(ratios)]
    return (float(np.percentile(ratios, 2.5)), float(np.percentile(ratios, 97.5))) if len(ratios) else (np.nan, np.nan)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The 95% Wilson score interval of a proportion k / n (success rates, mutation scores)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    mid, half = p + z * z / (2 * n), z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    # clipped: at k = 0 (k = n) the bound is 0 (1) exactly, which rounding can put a hair outside
    return (max(0.0, (mid - half) / (1 + z * z / n)), min(1.0, (mid + half) / (1 + z * z / n)))


def sign_test(lower: int, higher: int) -> float:
    """The exact two-sided sign test's p-value for ``lower`` pairs below and ``higher`` above (ties
    dropped): how often a fair coin splits as unevenly. Robust where a few long runs dominate a mean.
    Summed here, exactly, from the binomial's symmetric tails (scipy's ``binomtest`` gives the same
    and is the test's oracle, but importing ``scipy.stats`` costs every compare and report ~1 s)."""
    n = lower + higher
    tail = sum(math.comb(n, i) for i in range(min(lower, higher) + 1))
    return min(1.0, 2 * tail / 2**n) if n else 1.0


def paired_difference(cand: np.ndarray, base: np.ndarray) -> dict[str, Any]:
    """``cand`` against ``base``, pair by pair: the relative change of the total (sum(cand) /
    sum(base) - 1, None when the base sums to 0) with its interval, the mean difference with its
    interval, on how many pairs ``cand`` is lower, higher or equal, and the sign test's p-value of
    that split."""
    cand, base = np.asarray(cand, dtype=float), np.asarray(base, dtype=float)
    diff = cand - base
    total = base.sum()
    lower, higher = int((diff < 0).sum()), int((diff > 0).sum())
    return {"pairs": len(diff), "base_mean": float(base.mean()), "candidate_mean": float(cand.mean()),
            "relative": float(cand.sum() / total - 1.0) if total else None,
            "relative_ci": list(bootstrap_ratio(cand, base)) if total else None,
            "difference": float(diff.mean()), "difference_ci": list(bootstrap_mean(diff)),
            "lower": lower, "higher": higher, "equal": len(diff) - lower - higher,
            "sign_test_p": sign_test(lower, higher)}
