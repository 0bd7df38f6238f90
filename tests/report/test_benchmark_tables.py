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
    assert irl["a"].lo is not None and 0.0 <= irl["a"].lo <= irl["a"].mean <= irl["a"].hi <= 1.0
    # the mean column weighs each fold the same (not 8 + 4 episodes pooled): (5/8 + 3/4) / 2
    assert irl["mean"].mean == pytest.approx((5 / 8 + 3 / 4) / 2)
    assert irl["mean"].per_seed == {0: pytest.approx(0.5), 1: pytest.approx(0.875)}
    gt = result.cells["collided"]["ground_truth"]
    assert gt["a"].mean == 0.25 and gt["a"].lo is None and gt["mean"].mean == pytest.approx(0.125)
    assert result.seeds == [0, 1] and result.n_episodes == {"a": 4, "b": 2}


def test_paired_comparisons_pool_the_folds_and_holm_adjusts_them_all(result):
    rows = {(c.metric, c.test): c for c in result.comparisons}
    assert set(rows) == {("success", "McNemar"), ("collided", "McNemar"), ("collided_by_agent", "McNemar"),
                         ("orientation_change_deg", "Wilcoxon"), ("spl", "Wilcoxon"),
                         ("path_length_ratio", "Wilcoxon"), ("jerk_mean", "Wilcoxon")}
    success = rows[("success", "McNemar")]
    # 2 seeds x 6 pedestrians paired with the ground truth's one episode each; it always succeeds, irl_risk fails 4
    assert (success.n, success.detail) == (12, "0 / 4")
    assert success.effect == pytest.approx(-4 / 12) and success.p == pytest.approx(2 * 1 / 16)
    collided = rows[("collided", "McNemar")]
    # irl_risk collides where it fails (seed 0: sa 2, sa 3, sb 1; seed 1: sa 3), the ground truth on pedestrian 1 of
    # sa, paired with both seeds, where irl_risk succeeds: 4 / 2 discordant, p = 2 (1 + 6 + 15) / 2^6
    assert collided.detail == "4 / 2" and collided.p == pytest.approx(44 / 64)
    assert all(c.p_holm >= c.p for c in result.comparisons)
    assert rows[("path_length_ratio", "Wilcoxon")].p == 1.0     # identical values: no difference to rank


def test_the_floor_is_the_ground_truths_touching_fraction_per_scene(result):
    assert result.floor.to_dict("records") == [{"fold": "a", "scene": "sa", "episodes": 4, "touching": 0.25},
                                               {"fold": "b", "scene": "sb", "episodes": 2, "touching": 0.0}]


def test_markdown_summary_and_json(result):
    md = benchmark.markdown(result, params_hash="h", git_commit="c")
    assert "| method | a | b | mean |" in md and "## Collision floor" in md and "## Success per seed" in md
    assert "| `irl_risk` | 0.625 [" in md and "| 0.688 (0.500 / 0.875) |" in md
    summary = benchmark.summary(result, params_hash="h")
    assert summary.splitlines()[2] == "| `irl_risk` | 0.688 (0.500 / 0.875) | 0.312 | 1.50 |"
    data = json.loads(json.dumps(benchmark.to_json(result)))
    assert data["metrics"]["success"]["irl_risk"]["mean"]["mean"] == pytest.approx(0.6875)
    assert len(data["paired"]) == 7 and data["floor"][0]["touching"] == 0.25


def test_a_missing_evaluation_names_its_stage(tmp_path):
    from pipeline.benchmark_report import load

    params = Params()
    with pytest.raises(InputError, match=r"eth/irl_risk/episodes.parquet: not found \(run `make benchmark`, or the "
                                         r"dvc.yaml stage bench_evaluate_learned@eth-irl_risk\)"):
        load(params, tmp_path)
