"""Statistics with the seed as the unit: a learned method's intervals, its orders against others, its paired tests.

A learned method's result is a draw of a chaotic training run: another seed, or the same seed on another processor
(other float bits), gives another policy. The unit that varies is the seed, so a learned row's statistics are over
its seeds' means (docs/method.md §6 "Statistics"):

- the **confidence interval** of the mean (:func:`seed_interval`), the t interval over the S seed means,
  ``m ± t(S−1) · s / √S``;
- the **prediction interval** of a rerun: where the mean of S' new seeds (S' = S by default) falls,
  ``m ± t(S−1) · s · √(1/S + 1/S')``. A replication is checked against it;
- an **order** between two methods (:func:`order_verdict`) is stated where it holds in at least
  :data:`SEPARATED` of the resamples of each side's seeds and their prediction intervals do not overlap;
- a **paired test** (:func:`seed_unit_test`) tests each seed's pairs on their own and combines them as an
  intersection–union test: its p is the largest of the per-seed p-values, small only when the difference shows
  in every seed. That is valid whatever the dependence between the seeds (they share the pedestrians and a
  baseline's episodes); pooling 5 seeds × N pedestrians as 5N independent pairs understates p.

Intervals are clipped to the metric's range ([0, 1] for a rate). A deterministic baseline has one run: its
interval stays the episode bootstrap of ``metrics.json`` (:func:`socialnav.eval.stats.bootstrap_ci`). The
evaluation's hierarchical bootstrap over seeds and episodes (``seed_lo`` / ``seed_hi`` there) resamples 3 seeds
from 3 and understated how far apart seeds are; the report no longer shows it.

This lives in the report layer, not in :mod:`socialnav.eval`: the evaluate stages hash ``socialnav/eval``, and
these are read from their outputs.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats as _scipy_stats

from socialnav.eval.paired import mcnemar, pair_episodes, wilcoxon

UNIT_RANGE = (0.0, 1.0)
# Per-episode flags and fractions: their means are rates in [0, 1]. Every other metric but the learned rewards is
# a length, time, angle, count or ratio, never negative.
RATE_METRICS = frozenset({"success", "goal_reached", "collided", "timeout", "collided_by_agent",
                          "collided_by_pedestrian", "col_ii", "spl", "intimate_fraction", "personal_fraction"})


def metric_bounds(name: str) -> tuple[float, float] | None:
    """The range a metric's mean can take, which its seed intervals are clipped to (None: unbounded)."""
    if name in RATE_METRICS:
        return UNIT_RANGE
    if name.startswith("reward_"):
        return None
    return (0.0, math.inf)


ROUNDING = 1e-12   # SeedInterval.contains: far below any difference a table shows (3 decimals)


@dataclass(frozen=True)
class SeedInterval:
    """A learned row's mean over its seeds' means, with the confidence interval of that mean (``lo``, ``hi``) and
    the prediction interval of the mean of ``n_new`` new seeds (``pred_lo``, ``pred_hi``); NaN bounds with fewer
    than 2 seeds."""

    mean: float
    lo: float
    hi: float
    pred_lo: float
    pred_hi: float
    n: int
    n_new: int

    def contains(self, value: float) -> bool:
        """Whether ``value`` (a rerun's mean) falls inside the prediction interval (bounds included, to float
        rounding: seeds that all give one value make a zero-width interval, and the same value summed in another
        order can differ from it in the last bit)."""
        return bool(math.isfinite(value) and self.pred_lo - ROUNDING <= value <= self.pred_hi + ROUNDING)


def seed_interval(seed_means: Iterable[float], confidence: float, bounds: tuple[float, float] | None = None,
                  n_new: int | None = None) -> SeedInterval:
    """The t confidence interval of the mean of ``seed_means`` (one value per seed; NaN ones left out) and the
    prediction interval of the mean of ``n_new`` new seeds (default: as many as there are), both clipped to
    ``bounds``. See the module docstring for the formulas.

    ``confidence`` must lie in (0, 1); ``n_new`` must be ≥ 1 (ValueError).
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence!r}")
    x = np.asarray([v for v in seed_means if v is not None], np.float64)
    x = x[np.isfinite(x)]
    n = int(x.size)
    m_new = n if n_new is None else int(n_new)
    if m_new < 1:
        raise ValueError(f"n_new must be at least 1, got {n_new!r}")
    mean = float(x.mean()) if n else math.nan
    if n < 2:
        nan = math.nan
        return SeedInterval(mean, nan, nan, nan, nan, n, m_new)
    t = float(_scipy_stats.t.ppf(0.5 + confidence / 2.0, n - 1))
    sd = float(x.std(ddof=1))
    half = t * sd / math.sqrt(n)
    pred = t * sd * math.sqrt(1.0 / n + 1.0 / m_new)
    lo_b, hi_b = bounds if bounds is not None else (-math.inf, math.inf)

    def clip(v: float) -> float:
        return float(min(max(v, lo_b), hi_b))

    return SeedInterval(mean, clip(mean - half), clip(mean + half), clip(mean - pred), clip(mean + pred), n, m_new)


SEPARATED = 0.95   # the share of seed resamples an order must hold in to be stated


def order_share(a: Iterable[float], b: Iterable[float], n_resamples: int, rng: np.random.Generator) -> float:
    """The share of seed resamples in which the mean of ``a``'s seed means exceeds ``b``'s (strictly).

    Each resample draws as many of a's seed means as there are, with replacement, and independently b's (a
    deterministic method has one value, drawn every time). NaN values are left out; NaN when either side has
    none. ``share(a, b) ≥ SEPARATED`` is the test for stating "a above b".
    """
    x = np.asarray([v for v in a if v is not None], np.float64)
    y = np.asarray([v for v in b if v is not None], np.float64)
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    if x.size == 0 or y.size == 0 or n_resamples < 1:
        return math.nan
    ma = x[rng.integers(0, x.size, size=(n_resamples, x.size))].mean(axis=1)
    mb = y[rng.integers(0, y.size, size=(n_resamples, y.size))].mean(axis=1)
    return float(np.mean(ma > mb))


def _predicted(values: list[float], confidence: float, bounds: tuple[float, float] | None) -> tuple[float, float]:
    """Where a rerun's mean should fall: a learned side's prediction interval, a deterministic side's one value."""
    finite = [v for v in values if v is not None and math.isfinite(v)]
    if len(finite) == 1:
        return finite[0], finite[0]
    iv = seed_interval(finite, confidence, bounds)
    return iv.pred_lo, iv.pred_hi


def order_verdict(a: Iterable[float], b: Iterable[float], n_resamples: int, seed: int = 0,
                  confidence: float | None = 0.95,
                  bounds: tuple[float, float] | None = UNIT_RANGE) -> tuple[str, float]:
    """``("above" | "below" | "not separated", share)``: ``a`` against ``b``.

    An order is stated when it holds in at least :data:`SEPARATED` of the seed resamples (:func:`order_share`, one
    Generator seeded with ``seed`` for both directions, so the verdict is deterministic) and, unless
    ``confidence`` is None, a rerun would keep it: ``a``'s prediction interval lies wholly beyond ``b``'s (a
    deterministic side's is its value). With 3 seeds all on one side of a baseline the resample share is 1
    whatever their spread, so the share alone would state orders a rerun can reverse. The share returned is that
    of the stated direction or, when not separated, of the direction most resamples take.
    """
    a, b = list(a), list(b)
    rng = np.random.default_rng(seed)
    above = order_share(a, b, n_resamples, rng)
    below = order_share(b, a, n_resamples, rng)
    if confidence is None:
        apart_above = apart_below = True
    else:
        (a_lo, a_hi), (b_lo, b_hi) = _predicted(a, confidence, bounds), _predicted(b, confidence, bounds)
        apart_above, apart_below = a_lo > b_hi, a_hi < b_lo
    if above >= SEPARATED and apart_above:
        return "above", above
    if below >= SEPARATED and apart_below:
        return "below", below
    return "not separated", max(above, below)


def pair_by_seed(a: pd.DataFrame, b: pd.DataFrame, column: str) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """:func:`~socialnav.eval.paired.pair_episodes`' pairs split by seed: ``{seed: (a values, b values)}``, seeds
    ascending. A deterministic table (one seed) is paired with each seed of the other; two learned tables seed by
    seed on the seeds both have. The same checks and errors as ``pair_episodes``."""
    seeds_a, seeds_b = np.unique(a["seed"].to_numpy()), np.unique(b["seed"].to_numpy())
    if seeds_a.size <= 1 and seeds_b.size <= 1:
        return {int(seeds_b[0]) if seeds_b.size else 0: pair_episodes(a, b, column)}
    if seeds_a.size == 1:
        return {int(s): pair_episodes(a, b[b["seed"] == s], column) for s in seeds_b}
    if seeds_b.size == 1:
        return {int(s): pair_episodes(a[a["seed"] == s], b, column) for s in seeds_a}
    common = np.intersect1d(seeds_a, seeds_b)
    if common.size == 0:
        raise ValueError(f"a (seeds {seeds_a.tolist()}) and b (seeds {seeds_b.tolist()}) share no seed")
    return {int(s): pair_episodes(a[a["seed"] == s], b[b["seed"] == s], column) for s in common}


@dataclass(frozen=True)
class SeedUnitTest:
    """:func:`seed_unit_test`'s result: ``seeds`` tested, ``n`` pairs in all, the mean and the median of the
    paired differences a − b (over every pair; for a rate the mean is a's rate minus b's), each seed's p, ``p``
    (the largest of them) and, for rates, the discordant pairs summed over the seeds."""

    test: str
    seeds: int
    n: int
    mean_diff: float
    median_diff: float
    per_seed_p: dict[int, float]
    p: float
    a_only: int = 0
    b_only: int = 0


def seed_unit_test(pairs: dict[int, tuple[np.ndarray, np.ndarray]], rate: bool) -> SeedUnitTest:
    """McNemar (``rate``) or Wilcoxon on each seed's pairs, combined as an intersection–union test (see the module
    docstring): ``p = max`` over the seeds. NaN everywhere when there is no seed."""
    if not pairs:
        return SeedUnitTest("McNemar" if rate else "Wilcoxon", 0, 0, float("nan"), float("nan"), {}, float("nan"))
    per_seed, a_only, b_only, diffs = {}, 0, 0, []
    for seed, (x, y) in pairs.items():
        if rate:
            t = mcnemar(x, y)        # checks both sides are 0 / 1
            per_seed[seed] = t.p
            a_only, b_only = a_only + t.a_only, b_only + t.b_only
        else:
            per_seed[seed] = wilcoxon(x, y).p
        diffs.append(np.asarray(x, np.float64) - np.asarray(y, np.float64))
    d = np.concatenate(diffs)
    mean, median = (float(d.mean()), float(np.median(d))) if d.size else (float("nan"), float("nan"))
    return SeedUnitTest("McNemar" if rate else "Wilcoxon", len(pairs), int(d.size), mean, median, per_seed,
                        float(max(per_seed.values())), a_only, b_only)
