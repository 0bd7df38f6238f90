"""The summary flags a learned method whose seeds disagree by more than its interval is wide (issue 27)."""

from __future__ import annotations

import math
from types import SimpleNamespace

from socialnav.report.summary import SPREAD_MARK, seeds_disagree, summary_markdown


def test_seeds_that_span_more_than_the_interval_are_flagged():
    # The default run of 2026-12-16 on students001: gail_risk's seeds 0.090 / 0.400 / 0.437 span 0.347, wider than
    # its interval [0.103, 0.443] (0.340); irl_risk's 0.624 / 0.641 / 0.646 span 0.022 inside [0.609, 0.666].
    assert seeds_disagree(0.103, 0.443, [0.090, 0.400, 0.437])
    assert not seeds_disagree(0.609, 0.666, [0.624, 0.641, 0.646])
    assert not seeds_disagree(0.0, 0.5, [0.0, 0.5])                       # exactly the width: not more
    assert not seeds_disagree(0.1, 0.2, [0.9])                            # one seed has no spread
    assert not seeds_disagree(math.nan, 0.2, [0.0, 0.9])                  # no interval, no comparison
    assert seeds_disagree(0.1, 0.2, [0.0, math.nan, 0.9])                 # a missing seed is left out


def _result(success: float, lo: float, hi: float, per_seed: dict[int, float]):
    stats = {"success": SimpleNamespace(mean=success, lo=lo, hi=hi)}
    return SimpleNamespace(learned=True, stat=stats.get, per_seed=lambda key: per_seed)


def test_the_summary_marks_the_row_and_says_how_to_read_it():
    results = {"gail_risk": _result(0.309, 0.103, 0.443, {0: 0.090, 1: 0.400, 2: 0.437}),
               "irl_risk": _result(0.637, 0.609, 0.666, {0: 0.624, 1: 0.641, 2: 0.646})}
    inp = SimpleNamespace(methods=["irl_risk", "gail_risk"], result=lambda m, d: results.get(m), confidence=0.95,
                          params_hash="x", seeds=(0, 1, 2))
    text = summary_markdown(inp, ["a"])
    rows = {ln.split("|")[1].strip(): ln for ln in text.splitlines() if ln.startswith("| `")}
    assert rows["`gail_risk`"].split("|")[2].strip() == f"0.309 [0.103, 0.443] (0.090 / 0.400 / 0.437) {SPREAD_MARK}"
    assert SPREAD_MARK not in rows["`irl_risk`"]
    assert f"{SPREAD_MARK} the seeds' success spans more than the interval is wide" in text
    del results["gail_risk"]
    assert SPREAD_MARK not in summary_markdown(inp, ["a"])                # no flagged row, no note
