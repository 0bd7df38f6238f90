"""Confidence intervals (docs/method.md §6 "Statistics"): bootstrap over episodes, t interval over seeds."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
from scipy import stats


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
    idx = rng.integers(0, x.size, size=(n_resamples, x.size))
    means = x[idx].mean(axis=1)
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(means, [alpha, 1.0 - alpha])
    return float(lo), float(hi)


def t_interval(seed_means: np.ndarray, confidence: float) -> tuple[float | None, float | None]:
    """Student-t interval of the mean across seeds: m ± t_{(1+c)/2, n−1}·s/√n; (None, None) for < 2 seeds."""
    x = np.asarray(seed_means, np.float64)
    x = x[np.isfinite(x)]
    if x.size < 2:
        return None, None
    m = x.mean()
    half = stats.t.ppf((1.0 + confidence) / 2.0, df=x.size - 1) * x.std(ddof=1) / np.sqrt(x.size)
    return float(m - half), float(m + half)


def summarize(episodes: pd.DataFrame, columns: list[str], n_resamples: int, confidence: float,
              seed: int = 0) -> dict[str, dict]:
    """``{metric: {mean, boot_lo, boot_hi, seed_lo, seed_hi, n_seeds}}`` over the rows of ``episodes``.

    ``mean`` pools every episode of every seed (NaN left out, e.g. time to goal of episodes that
    never arrive); the bootstrap resamples those rows; the seed interval is a t interval of the
    per-seed means (null with one seed). One Generator seeded with ``seed`` serves every metric,
    in column order, so the result is deterministic.
    """
    rng = np.random.default_rng(seed)
    seeds = sorted(episodes["seed"].unique().tolist()) if len(episodes) else []
    out: dict[str, dict] = {}
    for col in columns:
        x = episodes[col].to_numpy(np.float64)
        lo, hi = bootstrap_ci(x, n_resamples, confidence, rng)
        per_seed = episodes.groupby("seed")[col].agg(lambda s: _nanmean(s.to_numpy(np.float64))).to_numpy()
        s_lo, s_hi = t_interval(per_seed, confidence)
        mean = _nanmean(x) if x.size else float("nan")
        out[col] = {"mean": _json_float(mean), "boot_lo": _json_float(lo), "boot_hi": _json_float(hi),
                    "seed_lo": s_lo, "seed_hi": s_hi, "n_seeds": len(seeds)}
    return out


def _json_float(x: float) -> float | None:
    """NaN becomes None (JSON null)."""
    x = float(x)
    return None if not np.isfinite(x) else x
