"""Seed-level statistics on known answers: t intervals, prediction intervals, orders by resampling the seeds."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from socialnav.report.seeds import metric_bounds, order_share, order_verdict, seed_interval


def test_seed_interval_known_answer_and_bad_input():
    iv = seed_interval([0.5, 0.6, 0.7, float("nan")], 0.95)           # a NaN seed is left out
    assert iv.n == 3 and iv.n_new == 3
    assert (iv.lo, iv.hi, iv.pred_lo, iv.pred_hi) == pytest.approx((0.351586, 0.848414, 0.248690, 0.951310), abs=1e-6)
    # More new seeds narrow the prediction towards the confidence interval, never below it.
    wide = seed_interval([0.5, 0.6, 0.7], 0.95, n_new=1000)
    assert iv.pred_lo < wide.pred_lo < iv.lo
    assert iv.contains(0.9) and not iv.contains(0.96) and not iv.contains(float("nan"))
    assert seed_interval([1.0, 1.0], 0.95, metric_bounds("success")).pred_hi == 1.0        # no spread: a point
    assert seed_interval([-0.2, 0.1, 0.2], 0.95, metric_bounds("collided")).lo == 0.0       # clipped
    assert metric_bounds("reward_high_risk") is None and metric_bounds("jerk_mean") == (0.0, float("inf"))
    lone = seed_interval([0.4], 0.95)
    assert lone.mean == 0.4 and np.isnan(lone.lo) and np.isnan(lone.pred_hi)
    with pytest.raises(ValueError, match="confidence"):
        seed_interval([0.1, 0.2], 1.0)
    with pytest.raises(ValueError, match="n_new"):
        seed_interval([0.1, 0.2], 0.95, n_new=0)


def test_order_share_against_an_exact_enumeration_and_verdicts():
    a, b = [0.4, 0.6, 0.8], 0.5
    exact = np.mean([sum(d) / 3 > b for d in itertools.product(a, repeat=3)])    # 27 equally likely resamples
    assert exact == pytest.approx(23 / 27)          # all but 0.4·3 and the three orders of 0.4, 0.4, 0.6
    assert order_share(a, [b], 40_000, np.random.default_rng(0)) == pytest.approx(exact, abs=0.01)
    assert order_verdict([0.80, 0.81, 0.82], [0.5], 2000) == ("above", 1.0)       # every seed above, tightly
    assert order_verdict([0.10, 0.11, 0.12], [0.50, 0.51, 0.52], 2000) == ("below", 1.0)
    # Every resample above 0.5, yet a rerun's mean may fall below it: 0.7 ± 4.3027 · 0.1 · √(2/3) = [0.349, 1.051].
    assert order_verdict([0.6, 0.7, 0.8], [0.5], 2000) == ("not separated", 1.0)
    assert order_verdict([0.6, 0.7, 0.8], [0.5], 2000, confidence=None) == ("above", 1.0)   # the share alone
    verdict, share = order_verdict(a, [b], 2000)
    assert verdict == "not separated" and 0.8 < share < 0.9        # above in 23 of 27
    assert order_verdict(a, [b], 2000) == order_verdict(a, [b], 2000)               # deterministic
    assert np.isnan(order_share([np.nan], [0.5], 10, np.random.default_rng(0)))
