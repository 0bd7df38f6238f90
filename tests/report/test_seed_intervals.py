"""Learned rows carry seed-level intervals: the t confidence interval of the mean and a rerun's prediction interval
(issue 49); baselines the mean alone."""

from __future__ import annotations

from pathlib import Path

import pytest

from socialnav.report.results import SEED_INTERVAL, EvalResult
from socialnav.report.summary import summary_markdown
from socialnav.report.tables import fmt_stat


def _result(method: str, per_seed: dict[int, float], mean: float | None = None) -> EvalResult:
    pooled = mean if mean is not None else sum(per_seed.values()) / len(per_seed)
    return EvalResult(method=method, dataset="a", n_episodes=10, seeds=tuple(per_seed),
                      metrics={"success": {"mean": pooled, "boot_lo": 0.4, "boot_hi": 0.8,
                                           "per_seed": {str(k): v for k, v in per_seed.items()}}},
                      path=Path("x"))


def test_a_learned_rows_interval_is_the_t_interval_over_its_seeds():
    # Worked by hand: seeds 0.5 / 0.6 / 0.7, mean 0.6, s = 0.1, t(0.975, 2) = 4.302653:
    # CI 0.6 ± 4.302653 · 0.1 / √3 = ± 0.248414; prediction of 3 new seeds 0.6 ± 4.302653 · 0.1 · √(2/3) = ± 0.351310.
    st = _result("irl_risk", {0: 0.5, 1: 0.6, 2: 0.7}).stat("success")
    assert st.interval == SEED_INTERVAL
    assert (st.mean, st.lo, st.hi) == pytest.approx((0.6, 0.351586, 0.848414), abs=1e-6)
    assert (st.pred_lo, st.pred_hi) == pytest.approx((0.248690, 0.951310), abs=1e-6)
    assert fmt_stat(st) == "0.600 [0.352, 0.848] ⟨0.249, 0.951⟩"


def test_a_rate_is_clipped_to_the_unit_interval_and_one_seed_has_no_seed_interval():
    st = _result("irl_risk", {0: 0.9, 1: 1.0, 2: 1.0}).stat("success")
    assert st.hi == 1.0 and st.pred_hi == 1.0 and 0.0 < st.pred_lo < st.lo < st.mean
    one = _result("irl_risk", {0: 0.7}).stat("success")                     # one seed: the episode bootstrap
    assert one.interval != SEED_INTERVAL and (one.lo, one.hi) == (0.4, 0.8)


def test_the_summary_shows_both_intervals_and_each_seed_for_learned_rows_only():
    results = {"irl_risk": _result("irl_risk", {0: 0.5, 1: 0.6, 2: 0.7}),
               "potential_field": EvalResult("potential_field", "a", 10, (), {"success": {"mean": 0.55}}, Path("x"))}

    class Inp:
        methods = ["irl_risk", "potential_field"]
        confidence, params_hash, seeds = 0.95, "x", (0, 1, 2)

        @staticmethod
        def result(m, d):
            return results.get(m)

    text = summary_markdown(Inp(), ["a"])
    rows = {ln.split("|")[1].strip(): ln.split("|")[2].strip() for ln in text.splitlines() if ln.startswith("| `")}
    assert rows["`irl_risk`"] == "0.600 [0.352, 0.848] ⟨0.249, 0.951⟩ (0.500 / 0.600 / 0.700)"
    assert rows["`potential_field`"] == "0.550"
    assert "prediction interval" in text and "‡" not in text


def test_orders_are_stated_only_where_the_seed_resamples_agree():
    results = {"irl_risk": _result("irl_risk", {0: 0.50, 1: 0.51, 2: 0.52}),
               "irl_risk_ttc_nc": _result("irl_risk_ttc_nc", {0: 0.90, 1: 0.91, 2: 0.92}),
               "potential_field": EvalResult("potential_field", "a", 10, (0,), {"success": {"mean": 0.8}}, Path("x")),
               "orca": EvalResult("orca", "a", 10, (0,), {"success": {"mean": 0.51}}, Path("x"))}

    class Inp:
        methods = list(results)
        confidence, params_hash, seeds = 0.95, "x", (0, 1, 2)

        @staticmethod
        def result(m, d):
            return results.get(m)

    text = summary_markdown(Inp(), ["a"])
    lines = [ln for ln in text.splitlines() if ln.startswith("- a")]
    # every irl_risk seed is below the potential field and every irl_risk_ttc_nc seed above, and their prediction
    # intervals (± 4.3027 · 0.01 · √(2/3) = ± 0.035) exclude it; orca's 0.51 lies inside irl_risk's: not separated
    assert lines[0] == ("- a, against `potential_field` (0.800): above: `irl_risk_ttc_nc` (1.00); "
                        "below: `irl_risk` (1.00)")
    assert lines[1].startswith("- a, against `orca` (0.510): above: `irl_risk_ttc_nc` (1.00); not separated: "
                               "`irl_risk` (0.")
    assert lines[2] == "- a: `irl_risk_ttc_nc` above `irl_risk` (1.00)"
