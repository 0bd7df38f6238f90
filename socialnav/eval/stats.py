"""Confidence intervals (docs/method.md §6 "Statistics"): bootstrap over episodes, and over seeds and episodes.

Both are percentile intervals of resampled means, so an interval always lies inside the range of
the data: a rate's interval inside [0, 1]. Across seeds the bootstrap is hierarchical (resample the
seeds, then each drawn seed's episodes): with 3 seeds a t interval of the three seed means could
run past 0 or 1 (e.g. [−0.151, 0.649] for a rate), the hierarchical bootstrap cannot.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

BOOTSTRAP_BLOCK = 1 << 22    # index draws per block of bootstrap resamples (64 MB of int64 and float64)


def _nanmean(x: np.ndarray, axis: int | None = None) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # all-NaN resamples give NaN, which is the answer
        return np.nanmean(x, axis=axis)


def bootstrap_ci(values: np.ndarray, n_resamples: int, confidence: float,
                 rng: np.random.Generator) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean over episodes; NaN entries are left out.

    Returns ``(lo, hi)``, NaN when no value is finite.
    """
    x = np.asarray(values, np.float64)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return float("nan"), float("nan")
    # In blocks of at most BOOTSTRAP_BLOCK draws: memory stays bounded whatever the resamples and episodes, and
    # the Generator gives the same draws in blocks as in one call, so the interval is the same.
    per_block = max(1, BOOTSTRAP_BLOCK // x.size)
    means = np.empty(n_resamples)
    for start in range(0, n_resamples, per_block):
        stop = min(n_resamples, start + per_block)
        means[start:stop] = x[rng.integers(0, x.size, size=(stop - start, x.size))].mean(axis=1)
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(means, [alpha, 1.0 - alpha])
    return float(lo), float(hi)


def hierarchical_bootstrap_ci(groups: list[np.ndarray], n_resamples: int, confidence: float,
                              rng: np.random.Generator) -> tuple[float | None, float | None]:
    """Percentile interval of the pooled mean, resampling the groups (seeds) and then each group's values
    (episodes), both with replacement; NaN values are left out.

    Each resample draws as many groups as there are, and for each drawn group as many of its values as
    it has; its statistic is the mean over every value drawn (the pooled mean, as the reported mean).
    ``(None, None)`` with fewer than 2 groups that have a finite value.
    """
    groups = [g[np.isfinite(g)] for g in (np.asarray(x, np.float64) for x in groups)]
    groups = [g for g in groups if g.size]
    S = len(groups)
    if S < 2:
        return None, None
    sizes = np.array([g.size for g in groups])
    chosen = rng.integers(0, S, size=(n_resamples, S))                 # [R, S] the groups drawn
    totals = np.zeros(n_resamples)
    for s, g in enumerate(groups):   # one vectorised draw per group for every slot that drew it (S small)
        r, _ = np.nonzero(chosen == s)
        if r.size:
            sums = g[rng.integers(0, g.size, size=(r.size, g.size))].sum(axis=1)
            np.add.at(totals, r, sums)
    means = totals / sizes[chosen].sum(axis=1)
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(means, [alpha, 1.0 - alpha])
    return float(lo), float(hi)


def summarize(episodes: pd.DataFrame, columns: list[str], n_resamples: int, confidence: float,
              seed: int = 0) -> dict[str, dict]:
    """``{metric: {mean, boot_lo, boot_hi, seed_lo, seed_hi, n_seeds, per_seed}}`` over the rows of ``episodes``.

    ``mean`` pools every episode of every seed (NaN left out, e.g. time to goal of episodes that
    never arrive); the bootstrap resamples those rows; the seed interval is the hierarchical
    bootstrap over seeds and their episodes (:func:`hierarchical_bootstrap_ci`; null with one seed);
    ``per_seed`` is ``{seed: mean}`` (JSON object keys are strings). One Generator seeded with ``seed``
    serves every metric, in column order, so the result is deterministic.
    """
    rng = np.random.default_rng(seed)
    seeds = sorted(episodes["seed"].unique().tolist()) if len(episodes) else []
    seed_of = episodes["seed"].to_numpy() if len(episodes) else np.zeros(0)
    by_seed = [np.flatnonzero(seed_of == s) for s in seeds]
    out: dict[str, dict] = {}
    for col in columns:
        x = episodes[col].to_numpy(np.float64)
        lo, hi = bootstrap_ci(x, n_resamples, confidence, rng)
        s_lo, s_hi = hierarchical_bootstrap_ci([x[idx] for idx in by_seed], n_resamples, confidence, rng)
        mean = _nanmean(x) if x.size else float("nan")
        per_seed = {str(s): _json_float(_nanmean(x[idx]) if idx.size else np.nan) for s, idx in zip(seeds, by_seed)}
        out[col] = {"mean": _json_float(mean), "boot_lo": _json_float(lo), "boot_hi": _json_float(hi),
                    "seed_lo": s_lo, "seed_hi": s_hi, "n_seeds": len(seeds), "per_seed": per_seed}
    return out


def _json_float(x: float | np.ndarray) -> float | None:
    """NaN becomes None (JSON null)."""
    x = float(x)
    return None if not np.isfinite(x) else x
