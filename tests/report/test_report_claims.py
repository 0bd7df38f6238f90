"""Known-answer cases of the claim checks and of the recording picks (no figures, fast)."""

from __future__ import annotations

import pandas as pd
from report_fixtures import BASELINES, FAILING, LEARNED, SEGMENTS, metric_means

from socialnav.report.claims import paper_claims
from socialnav.report.recordings import pick


def getter(table: dict, drop: tuple[str, ...] = ()):
    means = {(m, ds): metric_means(m, ds, table) for m in LEARNED + BASELINES for ds in ("students001", "zara")
             if m not in drop}

    def get(method: str, dataset: str, metric: str):
        return means.get((method, dataset), {}).get(metric)

    return get


def verdicts(get) -> dict[str, bool | None]:
    return {c.id: c.holds for c in paper_claims(get, SEGMENTS)}


def test_every_claim_holds_when_the_numbers_agree_with_the_paper():
    v = verdicts(getter({}))
    assert v == {k: True for k in v} and len(v) == 14


def test_claims_fail_when_the_numbers_contradict_the_paper():
    v = verdicts(getter(FAILING))
    for cid in ("a", "b.1", "b.2", "c.1", "c.2", "c.3", "d.a", "d.b.1", "d.b.2", "d.c.1", "d.c.2", "d.c.3", "e"):
        assert v[cid] is False, cid
    assert v["d.d"] is True          # drift is still larger on zara in the synthetic data


def test_potential_field_gap_must_be_about_nine_points():
    table = {"potential_field": (0.95, 0.12, 5.0, 1.4)}        # 35 points better than irl_risk's 0.60
    assert verdicts(getter(table))["c.1"] is False
    table = {"potential_field": (0.55, 0.12, 5.0, 1.4)}        # worse than irl_risk
    assert verdicts(getter(table))["c.1"] is False
    table = {"potential_field": (0.73, 0.12, 5.0, 1.4)}        # 13 points: within 9 ± 5
    assert verdicts(getter(table))["c.1"] is True


def test_claims_without_their_methods_are_not_measurable():
    v = verdicts(getter({}, drop=("irl_risk",)))
    assert all(v[c] is None for c in v if c != "e")
    v = verdicts(getter({}, drop=("potential_field",)))
    assert v["a"] is True and v["c.1"] is None and v["c.2"] is None


def test_one_comparator_missing_still_compares_with_the_others():
    claims = {c.id: c for c in paper_claims(getter({}, drop=("irl_sam_gc",)), SEGMENTS)}
    assert claims["a"].holds is True and "not run: irl_sam_gc" in claims["a"].measured


def test_recording_picks():
    index = pd.DataFrame({
        "file": [f"{i}.rrd" for i in range(6)],
        "method": ["a", "a", "b", "b", "c", "c"],
        "seed": 0, "scene": "s", "ped_id": range(6),
        "success": [True, True, False, True, False, True],
        "collisions": [0, 0, 5, 0, 2, 0],
        "steps": [10, 50, 90, 40, 70, 30],
        "drift_10": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
        "drift_200": [1.0, 2.0, 9.0, 4.0, 5.0, 6.0],
    })
    rows, col = pick(index, "collisions", 3)
    assert col == "collisions" and list(rows["ped_id"]) == [2, 4]
    rows, col = pick(index, "drift", 2)
    assert col == "drift_200" and list(rows["ped_id"]) == [2, 5]        # one per method, largest first
    rows, col = pick(index, "successes", 3)                              # median successful length 35
    assert col == "steps" and list(rows["ped_id"]) == [3, 5, 1]
    rows, col = pick(index.drop(columns=["drift_10", "drift_200"]), "drift", 1)
    assert col == "success" and list(rows["ped_id"]) == [2]             # failed, longest first
    assert pick(index, "collisions", 0)[0].empty


def test_recording_picks_from_the_bare_index():
    """The recordings index without the episodes join: contact_events, n_steps, outcome."""
    index = pd.DataFrame({"file": ["0.rrd", "1.rrd", "2.rrd"], "method": ["a", "b", "c"], "seed": 0,
                          "scene": "s", "ped_id": [0, 1, 2], "outcome": ["success", "collision", "timeout"],
                          "collided": [False, True, False], "contact_events": [0, 4, 0], "n_steps": [20, 80, 99]})
    rows, col = pick(index, "collisions", 3)
    assert col == "contact_events" and list(rows["ped_id"]) == [1]
    rows, col = pick(index, "drift", 3)
    assert col == "success" and list(rows["ped_id"]) == [2, 1]
    rows, col = pick(index, "successes", 3)
    assert col == "n_steps" and list(rows["ped_id"]) == [0]


def test_claim_c_is_also_judged_against_the_same_rate_potential_field():
    # potential_field_k10 decides every 10 frames: it reaches 0.55 (below irl_risk's 0.60) and collides more.
    table = {"potential_field_k10": (0.55, 0.30, 1.5, 1.4)}
    means = {(m, ds): metric_means(m, ds, table) for m in LEARNED + BASELINES + ["potential_field_k10"]
             for ds in ("students001", "zara")}

    def get(method, dataset, metric):
        return means.get((method, dataset), {}).get(metric)

    claims = {c.id: c for c in paper_claims(get, SEGMENTS, same_rate="potential_field_k10")}
    assert len(claims) == 20 and claims["c.1"].holds and claims["c.2"].holds and claims["c.3"].holds
    assert "decides every frame" in claims["c.1"].paper
    assert claims["c.1k"].holds is False and "-5.0 points" in claims["c.1k"].measured    # 9 ± 5 points expected
    assert claims["c.2k"].holds is True and claims["c.3k"].holds is False
    assert "potential_field_k10" in claims["d.c.2k"].paper and claims["d.c.2k"].dataset == "zara"
    # Without the same-rate baseline configured, only the every-frame rows.
    assert "c.1k" not in {c.id for c in paper_claims(get, SEGMENTS)}
