"""Confidence intervals on known data."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from socialnav.eval.stats import bootstrap_ci, hierarchical_bootstrap_ci, summarize


def test_constant_data_gives_zero_width_intervals():
    lo, hi = bootstrap_ci(np.full(50, 0.7), 200, 0.95, np.random.default_rng(0))
    assert lo == pytest.approx(0.7) and hi == pytest.approx(0.7)
    assert hierarchical_bootstrap_ci([np.full(5, 2.0)] * 3, 200, 0.95, np.random.default_rng(0)) == (2.0, 2.0)


def test_hierarchical_bootstrap_by_hand():
    # Two seeds of equal size, constant within each (0 and 1): a resample draws {0,0}, {0,1} or {1,1} with
    # probabilities 1/4, 1/2, 1/4, so its mean is 0, 0.5 or 1 and the 95% interval is [0, 1].
    rng = np.random.default_rng(0)
    assert hierarchical_bootstrap_ci([np.zeros(4), np.ones(4)], 4000, 0.95, rng) == (0.0, 1.0)
    # A 40% interval takes the 30% and 70% quantiles of those means: both 0.5.
    assert hierarchical_bootstrap_ci([np.zeros(4), np.ones(4)], 4000, 0.4, rng) == (0.5, 0.5)
    assert hierarchical_bootstrap_ci([np.ones(3)], 100, 0.95, rng) == (None, None)
    assert hierarchical_bootstrap_ci([np.ones(3), np.full(3, np.nan)], 100, 0.95, rng) == (None, None)


def test_a_rates_interval_across_seeds_stays_inside_zero_one():
    # Three seeds that disagree as irl_risk's did (0.085, 0.407, 0.254 over 410 episodes): a t interval of
    # the three means runs below 0 for such a spread; the hierarchical bootstrap stays inside [0, 1]
    # and still covers the pooled mean.
    rng = np.random.default_rng(2)
    seeds = [(rng.random(410) < p).astype(float) for p in (0.0, 0.05, 0.9)]
    lo, hi = hierarchical_bootstrap_ci(seeds, 1000, 0.95, np.random.default_rng(0))
    pooled = np.concatenate(seeds).mean()
    assert 0.0 <= lo < pooled < hi <= 1.0
    a = hierarchical_bootstrap_ci(seeds, 500, 0.95, np.random.default_rng(5))
    assert a == hierarchical_bootstrap_ci(seeds, 500, 0.95, np.random.default_rng(5))     # deterministic


def test_bootstrap_is_deterministic_and_covers_the_mean():
    x = np.random.default_rng(1).normal(size=300)
    a = bootstrap_ci(x, 500, 0.95, np.random.default_rng(7))
    b = bootstrap_ci(x, 500, 0.95, np.random.default_rng(7))
    assert a == b and a[0] < x.mean() < a[1]
    assert a[1] - a[0] == pytest.approx(2 * 1.96 * x.std() / np.sqrt(300), rel=0.2)
    assert np.isnan(bootstrap_ci(np.full(3, np.nan), 10, 0.95, np.random.default_rng(0))[0])


def test_summarize_seeds():
    df = pd.DataFrame({"seed": [0, 0, 1, 1, 2, 2], "success": [1.0, 1.0, 0.0, 1.0, 1.0, 0.0],
                       "time_to_goal_s": [1.0, np.nan, np.nan, 2.0, 3.0, np.nan]})
    s = summarize(df, ["success", "time_to_goal_s"], 100, 0.95)
    assert s["success"]["n_seeds"] == 3 and s["success"]["mean"] == pytest.approx(4 / 6)
    assert 0.0 <= s["success"]["seed_lo"] <= 4 / 6 <= s["success"]["seed_hi"] <= 1.0
    assert s["time_to_goal_s"]["seed_lo"] >= 1.0 and s["time_to_goal_s"]["seed_hi"] <= 3.0
    assert s["time_to_goal_s"]["mean"] == pytest.approx(2.0)
    one = summarize(df[df.seed == 0], ["success"], 100, 0.95)["success"]
    assert one["seed_lo"] is None and one["seed_hi"] is None and one["boot_lo"] == one["boot_hi"] == 1.0
