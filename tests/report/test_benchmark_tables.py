"""The benchmark's tables on hand-built episodes: fold cells, the mean of fold means, paired tests, the floor."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from socialnav.config import Params
from socialnav.errors import InputError
from socialnav.report import benchmark


def _episodes(method: str, scene: str, success: list[bool], seed: int = 0, collided: list[bool] | None = None,
              orientation: list[float] | None = None) -> pd.DataFrame:
    n = len(success)
    collided = collided if collided is not None else [not s for s in success]
    return pd.DataFrame({
        "method": method, "seed": np.int64(seed), "dataset": "x", "scene": scene,
        "ped_id": np.arange(n, dtype=np.int64),
        "success": success, "collided": collided, "collided_by_agent": collided,
        "orientation_change_deg": orientation if orientation is not None else np.linspace(1.0, 2.0, n),
        "spl": np.where(success, 0.9, 0.0), "path_length_ratio": np.full(n, 1.1), "min_ttc_s": np.full(n, 2.0),
        "jerk_mean": np.full(n, 10.0),
    })


T, F = True, False


@pytest.fixture(scope="module")
def episodes() -> dict:
    # fold a: scene sa (4 pedestrians), fold b: scene sb (2). irl_risk has seeds 0 and 1.
    return {
        ("a", "irl_risk"): pd.concat([_episodes("irl_risk", "sa", [T, T, F, F], 0),
                                      _episodes("irl_risk", "sa", [T, T, T, F], 1)], ignore_index=True),
        ("b", "irl_risk"): pd.concat([_episodes("irl_risk", "sb", [T, F], 0),
                                      _episodes("irl_risk", "sb", [T, T], 1)], ignore_index=True),
        ("a", "ground_truth"): _episodes("ground_truth", "sa", [T, T, T, T], collided=[F, T, F, F]),
        ("b", "ground_truth"): _episodes("ground_truth", "sb", [T, T], collided=[F, F]),
    }


@pytest.fixture(scope="module")
def result(episodes) -> benchmark.Benchmark:
    return benchmark.build(episodes, ["a", "b"], ["irl_risk", "ground_truth"], "irl_risk", 200, 0.95)


def test_fold_cells_and_the_mean_of_fold_means(result):
    irl = result.cells["success"]["irl_risk"]
    assert irl["a"].mean == pytest.approx(5 / 8) and irl["b"].mean == pytest.approx(3 / 4)
    assert irl["a"].per_seed == {0: 0.5, 1: 0.75} and irl["b"].per_seed == {0: 0.5, 1: 1.0}
    # Two seeds, t(0.975, 1) = 12.706: fold a's 0.5 / 0.75 give 0.625 ± 12.706 · 0.177 / √2 = ± 1.59, clipped to the
    # rate's [0, 1], and the prediction interval as well.
    assert (irl["a"].lo, irl["a"].hi, irl["a"].pred_lo, irl["a"].pred_hi) == (0.0, 1.0, 0.0, 1.0)
    # the mean column weighs each fold the same (not 8 + 4 episodes pooled): (5/8 + 3/4) / 2
    assert irl["mean"].mean == pytest.approx((5 / 8 + 3 / 4) / 2)
    assert irl["mean"].per_seed == {0: pytest.approx(0.5), 1: pytest.approx(0.875)}
    # the orientation change is the same for both seeds: no spread, a point interval
    turn = result.cells["orientation_change_deg"]["irl_risk"]["mean"]
    assert (turn.lo, turn.hi, turn.pred_lo, turn.pred_hi) == pytest.approx((1.5, 1.5, 1.5, 1.5))
    gt = result.cells["collided"]["ground_truth"]
    assert gt["a"].mean == 0.25 and gt["a"].lo is None and gt["mean"].mean == pytest.approx(0.125)
    assert result.seeds == [0, 1] and result.n_episodes == {"a": 4, "b": 2}


def test_paired_comparisons_pool_the_folds_and_holm_adjusts_them_all(result):
    rows = {(c.metric, c.test): c for c in result.comparisons}
    assert set(rows) == {("success", "McNemar"), ("collided", "McNemar"), ("collided_by_agent", "McNemar"),
                         ("orientation_change_deg", "Wilcoxon"), ("spl", "Wilcoxon"),
                         ("path_length_ratio", "Wilcoxon"), ("jerk_mean", "Wilcoxon")}
    success = rows[("success", "McNemar")]
    # 2 seeds x 6 pedestrians paired with the ground truth's one episode each; it always succeeds. The seed is the
    # unit: seed 0 fails 3 (p = 2 / 2^3), seed 1 fails 1 (p = 1); p is the larger. The mean paired difference -4/12.
    assert (success.n, success.seeds, success.detail) == (12, 2, "0 / 4")
    assert success.effect == pytest.approx(-4 / 12) and success.median == 0.0 and success.p == pytest.approx(1.0)
    collided = rows[("collided", "McNemar")]
    # irl_risk collides where it fails (seed 0: sa 2, sa 3, sb 1; seed 1: sa 3), the ground truth on pedestrian 1 of
    # sa, where irl_risk succeeds: seed 0 3 / 1 discordant, p = 2 (1 + 4) / 2^4; seed 1 1 / 1, p = 1
    assert collided.detail == "4 / 2" and collided.effect == pytest.approx(2 / 12) and collided.p == 1.0
    from socialnav.report.seeds import pair_by_seed, seed_unit_test
    per_seed = seed_unit_test(pair_by_seed(_drop_seed_1(episodes_for_test()), _gt(), "collided"), rate=True)
    assert per_seed.per_seed_p == {0: pytest.approx(10 / 16)} and per_seed.p == pytest.approx(10 / 16)
    assert all(c.p_holm >= c.p for c in result.comparisons)
    assert rows[("path_length_ratio", "Wilcoxon")].p == 1.0     # identical values: no difference to rank


def test_orders_on_the_mean_and_the_second_reference(episodes):
    more = dict(episodes)
    for fold, scene, n in (("a", "sa", 4), ("b", "sb", 2)):
        more[(fold, "potential_field")] = _episodes("potential_field", scene, [T] * (n - 1) + [F])
        more[(fold, "irl_risk_ttc_nc")] = pd.concat([_episodes("irl_risk_ttc_nc", scene, [T] * n, s) for s in (0, 1)],
                                                    ignore_index=True)
    b = benchmark.build(more, ["a", "b"], ["irl_risk", "irl_risk_ttc_nc", "potential_field"], "irl_risk", 200, 0.95)
    # potential_field's mean success (3/4 + 1/2) / 2 = 0.625; irl_risk's seeds 0.5 / 0.875 straddle it; irl_risk_ttc_nc
    # succeeds everywhere: above it, always. Above irl_risk in every resample too, but irl_risk's two seeds predict a
    # rerun anywhere in [0, 1]: not separated.
    lines = benchmark.mean_orders(b)
    assert lines[0].startswith("- against `potential_field` (0.625): above: `irl_risk_ttc_nc` (1.00); not separated: "
                               "`irl_risk` (0.")
    assert lines[1] == "- `irl_risk_ttc_nc` and `irl_risk` not separated (1.00)"
    # irl_risk_ttc_nc is a second reference: compared with potential_field too, and with irl_risk once
    pairs = [(c.reference, c.method) for c in b.comparisons if c.metric == "success"]
    assert pairs == [("irl_risk", "irl_risk_ttc_nc"), ("irl_risk", "potential_field"),
                     ("irl_risk_ttc_nc", "potential_field")]


def episodes_for_test() -> pd.DataFrame:
    return pd.concat([_episodes("irl_risk", "sa", [T, T, F, F], 0), _episodes("irl_risk", "sb", [T, F], 0),
                      _episodes("irl_risk", "sa", [T, T, T, F], 1)], ignore_index=True)


def _drop_seed_1(df: pd.DataFrame) -> pd.DataFrame:
    return df[df["seed"] == 0]


def _gt() -> pd.DataFrame:
    return pd.concat([_episodes("ground_truth", "sa", [T, T, T, T], collided=[F, T, F, F]),
                      _episodes("ground_truth", "sb", [T, T], collided=[F, F])], ignore_index=True)


def test_the_floor_is_the_ground_truths_touching_fraction_per_scene(result):
    assert result.floor.to_dict("records") == [{"fold": "a", "scene": "sa", "episodes": 4, "touching": 0.25},
                                               {"fold": "b", "scene": "sb", "episodes": 2, "touching": 0.0}]


def test_markdown_summary_and_json(result):
    md = benchmark.markdown(result, params_hash="h", git_commit="c")
    assert "| method | a | b | mean |" in md and "## Collision floor" in md and "## Success per seed" in md
    assert "| `irl_risk` | 0.625 [0.000, 1.000] ⟨0.000, 1.000⟩ |" in md
    assert "| 0.688 [0.000, 1.000] ⟨0.000, 1.000⟩ (0.500 / 0.875) |" in md and "prediction interval" in md
    summary = benchmark.summary(result, params_hash="h")
    assert summary.splitlines()[2] == ("| `irl_risk` | 0.688 [0.000, 1.000] ⟨0.000, 1.000⟩ (0.500 / 0.875) | "
                                       "0.312 [0.000, 1.000] ⟨0.000, 1.000⟩ | 1.50 [1.50, 1.50] ⟨1.50, 1.50⟩ |")
    assert summary.splitlines()[3].startswith("| `ground_truth` | 1.000 | ")      # a baseline: its mean alone
    assert "against `potential_field`" not in summary                                  # no such reference ran
    data = json.loads(json.dumps(benchmark.to_json(result)))
    assert data["metrics"]["success"]["irl_risk"]["mean"]["mean"] == pytest.approx(0.6875)
    assert data["metrics"]["success"]["irl_risk"]["mean"]["pred_hi"] == 1.0
    assert len(data["paired"]) == 7 and data["floor"][0]["touching"] == 0.25


def test_a_missing_evaluation_names_its_stage(tmp_path):
    from pipeline.benchmark_report import load

    params = Params()
    with pytest.raises(InputError, match=r"eth/irl_risk/episodes.parquet: not found \(run `make benchmark`, or the "
                                         r"dvc.yaml stage bench_evaluate_learned@eth-irl_risk\)"):
        load(params, tmp_path)


def test_the_other_crowd_sits_beside_the_main_protocol(episodes):
    reactive = dict(episodes)
    reactive[("a", "ground_truth")] = _episodes("ground_truth", "sa", [T, T, F, T], collided=[F, F, T, F])
    main = benchmark.build(episodes, ["a", "b"], ["irl_risk", "ground_truth"], "irl_risk", 200, 0.95)
    other = benchmark.build(reactive, ["a", "b"], ["irl_risk", "ground_truth"], "irl_risk", 200, 0.95, paired=False)
    assert other.comparisons == []                       # another crowd's benchmark: its tables only
    b = benchmark.with_crowds(main, "replay", {"reactive": other})
    summary = benchmark.summary(b, params_hash="h")
    assert summary.splitlines()[0] == ("| method | mean success | mean collided | mean deg/step | reactive: success | "
                                       "reactive: collided |")
    # ground truth against the reactive crowd: fold a 3/4, fold b 1 -> 0.875; collided (1/4 + 0) / 2 = 0.125
    assert summary.splitlines()[3] == "| `ground_truth` | 1.000 | 0.125 | 1.50 | 0.875 | 0.125 |"
    md = benchmark.markdown(b, params_hash="h", git_commit="c")
    assert "## Against the reactive crowd" in md and "### Goal-reaching rate (success), reactive crowd" in md
    data = json.loads(json.dumps(benchmark.to_json(b)))
    assert data["crowd"] == "replay"
    assert data["crowds"]["reactive"]["metrics"]["success"]["ground_truth"]["mean"]["mean"] == 0.875


def test_how_each_method_fails_is_one_class_per_episode(tmp_path):
    from socialnav.report.figures import fold_outcome_figure

    df = _episodes("irl_risk", "sa", [T, F, F, F, F, F])
    df["outcome"] = ["success", "goal_after_collision", "collision", "collision", "timeout", "timeout"]
    df["collided"] = [F, T, T, T, F, F]
    df["collided_by_agent"] = [F, T, T, F, F, F]     # the third collision was the pedestrians'
    df["end_density"] = [0.0, 2.0, 4.0, 3.0, 1.0, 0.0]
    df["end_goal_distance"] = [0.0, 0.0, 1.0, 1.0, 2.0, 6.0]
    got = benchmark.failure_breakdown(df)
    assert got == pytest.approx({"success": 1 / 6, "goal after collision": 1 / 6, "collision, agent's": 1 / 6,
                                 "collision, pedestrian's": 1 / 6, "timeout": 2 / 6,
                                 "density": 2.0,            # median over the five failed episodes: 2, 4, 3, 1, 0
                                 "left_m": 4.0})            # median over the two timeouts: 2, 6
    assert sum(got[k] for k in benchmark.FAILURE_CLASSES) == pytest.approx(1.0)
    older = df.drop(columns=["end_density", "end_goal_distance"])     # episodes from before those columns
    assert np.isnan(benchmark.failure_breakdown(older)["density"])
    gt = _episodes("ground_truth", "sa", [T] * 6, collided=[F] * 6)
    gt["outcome"] = "success"
    b = benchmark.with_crowds(benchmark.build({("a", "irl_risk"): df, ("a", "ground_truth"): gt}, ["a"],
                                              ["irl_risk", "ground_truth"], "irl_risk", 50, 0.95), "replay", {})
    md = benchmark.markdown(b, params_hash="h", git_commit="c")
    assert "## How each method fails (replay crowd)" in md and "### a" in md
    assert "| `irl_risk` | 0.167 | 0.167 | 0.167 | 0.167 | 0.333 | 2.0 | 4.00 |" in md
    assert "| `ground_truth` | 1.000 | 0.000 | 0.000 | 0.000 | 0.000 | — | — |" in md
    assert benchmark.to_json(b)["failures"]["irl_risk"]["a"]["timeout"] == pytest.approx(1 / 3)
    points = benchmark.outcome_points(b)
    assert points["replay"]["irl_risk"]["a"] == pytest.approx((0.5, 1 / 6))
    png = fold_outcome_figure(tmp_path / "o.png", ["a"], {**points, "reactive": points["replay"]})
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
