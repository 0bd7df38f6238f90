"""Paired comparisons of two methods evaluated on the same episodes: pairing, McNemar, Wilcoxon, Holm.

Two methods' episodes are paired by (seed, scene, ped_id). A method with one seed (a deterministic
baseline) has one outcome per pedestrian, which is its outcome on any seed: it is paired with every
seed of the other. Two methods with several seeds are paired seed by seed, on the seeds both have.
Rates (``success``, ``collided``) are compared with the exact McNemar test, continuous metrics with the
Wilcoxon signed-rank test, and a family of p-values is adjusted with Holm–Bonferroni.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

KEYS = ["seed", "scene", "ped_id"]   # an episode
SHOWN = 5                            # missing keys named in an error message


@dataclass(frozen=True)
class McNemar:
    """Exact McNemar test on paired booleans: ``n`` pairs, ``a_only`` (a true, b false), ``b_only``, ``p``."""

    n: int
    a_only: int
    b_only: int
    p: float


@dataclass(frozen=True)
class Wilcoxon:
    """Wilcoxon signed-rank test on paired values: ``n`` pairs, ``median_diff`` (median of a − b),
    ``statistic`` (scipy's: the smaller of the two rank sums), ``p``."""

    n: int
    median_diff: float
    statistic: float
    p: float


def pair_episodes(a: pd.DataFrame, b: pd.DataFrame, column: str) -> tuple[np.ndarray, np.ndarray]:
    """The values of ``column`` for methods ``a`` and ``b`` on the same episodes.

    Episodes are keyed by (seed, scene, ped_id). A table with one seed is paired with every seed of the
    other; two tables with several seeds are paired seed by seed on the seeds both have. The pairs come
    sorted by (seed, scene, ped_id), the seed being the other table's where one table has one seed; pairs
    where either value is NaN are dropped.

    Raises
    ------
    ValueError
        When a table lacks a key column or ``column``, repeats an episode, when the paired seeds of the two
        tables do not cover the same (scene, ped_id) (the message names the first missing keys), or when two
        tables with several seeds share no seed.
    """
    if column in KEYS:
        raise ValueError(f"cannot compare the key column {column!r}")
    ta, tb = _keyed(a, column, "a"), _keyed(b, column, "b")
    seeds_a, seeds_b = np.unique(ta["seed"].to_numpy()), np.unique(tb["seed"].to_numpy())
    if seeds_a.size == 0 or seeds_b.size == 0:     # an empty table: every episode of the other is missing
        pass
    elif seeds_a.size == 1:                        # a deterministic baseline: over the other's seeds
        ta = _over_seeds(ta, seeds_b)
    elif seeds_b.size == 1:
        tb = _over_seeds(tb, seeds_a)
    else:
        common = np.intersect1d(seeds_a, seeds_b)
        if common.size == 0:
            raise ValueError(f"a (seeds {seeds_a.tolist()}) and b (seeds {seeds_b.tolist()}) share no seed")
        ta, tb = ta[ta["seed"].isin(common)], tb[tb["seed"].isin(common)]
    merged = ta.merge(tb, on=KEYS, how="outer", indicator=True)
    side = merged["_merge"].to_numpy()
    if (side != "both").any():
        raise ValueError("a and b do not cover the same (scene, ped_id): "
                         + "; ".join(_missing(merged[side == only], where)
                                     for only, where in (("left_only", "a"), ("right_only", "b"))
                                     if (side == only).any()))
    merged = merged.sort_values(KEYS, ignore_index=True)
    x, y = merged["_value_a"].to_numpy(), merged["_value_b"].to_numpy()
    keep = pd.notna(x) & pd.notna(y)
    return x[keep], y[keep]


def mcnemar(a: np.ndarray, b: np.ndarray) -> McNemar:
    """Exact two-sided McNemar test of paired booleans ``a`` and ``b``.

    With ``k = min(a_only, b_only)`` and ``d = a_only + b_only`` discordant pairs,
    ``p = min(1, 2 · BinomCDF(k; d, 1/2))``; ``p = 1`` when ``d == 0``.
    """
    x, y = _paired(a, b)
    x, y = _booleans(x, "a"), _booleans(y, "b")
    a_only, b_only = int(np.count_nonzero(x & ~y)), int(np.count_nonzero(~x & y))
    d = a_only + b_only
    if d == 0:
        return McNemar(n=x.size, a_only=0, b_only=0, p=1.0)
    from scipy.stats import binom  # imported here: scipy is slow to import

    p = min(1.0, 2.0 * float(binom.cdf(min(a_only, b_only), d, 0.5)))
    return McNemar(n=x.size, a_only=a_only, b_only=b_only, p=p)


def wilcoxon(a: np.ndarray, b: np.ndarray) -> Wilcoxon:
    """Two-sided Wilcoxon signed-rank test of the differences ``a − b`` (scipy.stats.wilcoxon).

    Zero differences are dropped (``zero_method="wilcox"``); ``median_diff`` is the median of every
    difference, zeros included. scipy chooses the method (``method="auto"``): the exact null distribution
    for small n without ties or zeros, otherwise the normal approximation (scipy ≥ 1.13: an exact
    sign-flip permutation for n ≤ 13). With no pair, or every difference zero, ``p = 1`` and
    ``statistic`` is NaN (scipy is not called).

    Raises
    ------
    ValueError
        On a NaN or infinite value (:func:`pair_episodes` drops NaN pairs).
    """
    x, y = _paired(a, b)
    d = x.astype(np.float64) - y.astype(np.float64)
    if not np.isfinite(d).all():
        raise ValueError("wilcoxon: a − b has NaN or infinite values")
    median = float(np.median(d)) if d.size else float("nan")
    if not d.any():
        return Wilcoxon(n=d.size, median_diff=median, statistic=float("nan"), p=1.0)
    from scipy.stats import wilcoxon as scipy_wilcoxon  # imported here: scipy is slow to import

    res = scipy_wilcoxon(d, zero_method="wilcox", alternative="two-sided")
    return Wilcoxon(n=d.size, median_diff=median, statistic=float(res.statistic), p=float(res.pvalue))


def holm(p: Sequence[float]) -> np.ndarray:
    """Holm–Bonferroni adjusted p-values, in the order of ``p``.

    With the m finite p-values sorted ascending, ``adjusted_(i) = max_{j ≤ i} min(1, (m − j) · p_(j))``
    (0-based). NaN entries stay NaN and do not count in m.

    Raises
    ------
    ValueError
        On a value outside [0, 1].
    """
    x = np.asarray(p, np.float64).reshape(-1)
    out = np.full(x.shape, np.nan)
    valid = np.flatnonzero(~np.isnan(x))
    if ((x[valid] < 0) | (x[valid] > 1)).any():
        raise ValueError(f"holm: p-values must lie in [0, 1], got {x[valid][(x[valid] < 0) | (x[valid] > 1)]}")
    m = valid.size
    order = valid[np.argsort(x[valid], kind="stable")]
    out[order] = np.maximum.accumulate(np.minimum(1.0, (m - np.arange(m)) * x[order]))
    return out


def _keyed(df: pd.DataFrame, column: str, name: str) -> pd.DataFrame:
    """The key columns and ``column`` (renamed ``_value_<name>``) of ``df``, checked."""
    absent = [c for c in (*KEYS, column) if c not in df.columns]
    if absent:
        raise ValueError(f"{name} has no column {', '.join(map(repr, absent))}")
    t = df[[*KEYS, column]].rename(columns={column: f"_value_{name}"})
    repeated = t.duplicated(KEYS)
    if repeated.any():
        raise ValueError(f"{name} repeats episodes (seed, scene, ped_id): {_first(t.loc[repeated, KEYS])}")
    return t


def _over_seeds(t: pd.DataFrame, seeds: np.ndarray) -> pd.DataFrame:
    """``t``'s rows repeated for each of ``seeds``, as those seeds."""
    return t.drop(columns="seed").merge(pd.DataFrame({"seed": seeds.astype(np.int64)}), how="cross")


def _missing(rows: pd.DataFrame, where: str) -> str:
    """``rows`` (present in ``where`` only) named by their (scene, ped_id), first few, and their seeds."""
    seeds = np.unique(rows["seed"].to_numpy()).tolist()
    return f"in {where} only {_first(rows[['scene', 'ped_id']].drop_duplicates())} on seeds {seeds}"


def _first(keys: pd.DataFrame) -> str:
    """The first SHOWN rows of ``keys`` as tuples, and how many more."""
    shown = [tuple(r) for r in keys.head(SHOWN).itertuples(index=False)]
    text = ", ".join(repr(tuple(v.item() if isinstance(v, np.generic) else v for v in r)) for r in shown)
    return text + (f" and {len(keys) - SHOWN} more" if len(keys) > SHOWN else "")


def _paired(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``a`` and ``b`` as 1-D arrays of one length."""
    x, y = np.asarray(a).reshape(-1), np.asarray(b).reshape(-1)
    if x.shape != y.shape:
        raise ValueError(f"paired arrays differ in length: {x.size} and {y.size}")
    return x, y


def _booleans(x: np.ndarray, name: str) -> np.ndarray:
    """``x`` as booleans; only 0 and 1 are accepted otherwise (NaN is not)."""
    if x.dtype == bool:
        return x
    if x.dtype == object:
        x = x.astype(np.float64)
    if not np.isin(x, (0, 1)).all():
        raise ValueError(f"mcnemar: {name} is not boolean (values other than 0 and 1)")
    return x.astype(bool)
