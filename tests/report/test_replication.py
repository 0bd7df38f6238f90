"""Replication, measured: a replica's means against the first run's prediction intervals, and `socialnav replicate`
orchestrating its clones (with a stand-in for the benchmark run)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
import yaml

from pipeline.tools import replicate
from socialnav.config import load_params
from socialnav.errors import InputError
from socialnav.params_edit import set_value
from socialnav.report import replication

REPO = Path(__file__).resolve().parents[2]


def _bench(seeds: list[int], success: dict[str, dict[int, float]], collided: float = 0.1) -> dict:
    """A benchmark.json of irl_risk on fold a (``success[fold] = {seed: value}``) and one baseline."""
    def cell(per_seed: dict[int, float]) -> dict:
        return {"mean": sum(per_seed.values()) / len(per_seed), "per_seed": {str(k): v for k, v in per_seed.items()}}

    metrics = {"success": {"irl_risk": {f: cell(v) for f, v in success.items()},
                           "potential_field": {f: {"mean": 0.8, "per_seed": {"0": 0.8}} for f in success}},
               "collided": {"irl_risk": {f: cell({s: collided for s in v}) for f, v in success.items()}}}
    return {"folds": [f for f in success if f != "mean"], "seeds": seeds, "metrics": metrics}


FIRST = _bench([0, 1, 2], {"a": {0: 0.5, 1: 0.6, 2: 0.7}, "mean": {0: 0.5, 1: 0.6, 2: 0.7}})


def test_a_replica_mean_is_checked_against_the_prediction_interval_for_its_seeds():
    # Worked by hand: 0.5 / 0.6 / 0.7 predict the mean of 3 new seeds in 0.6 ± 4.302653 · 0.1 · √(2/3) = ± 0.351310.
    inside = _bench([3, 4, 5], {"a": {3: 0.9, 4: 0.9, 5: 0.9}, "mean": {3: 0.97, 4: 0.97, 5: 0.97}})
    rows = replication.rows(FIRST, {"seeds": inside}, 0.95)
    by = {(r.fold, r.metric): r for r in rows}
    assert [r.method for r in rows] == ["irl_risk"] * 4            # the baseline (one seed) is no learned row
    a = by[("a", "success")]
    assert (a.pred_lo, a.pred_hi, a.n_new) == pytest.approx((0.248690, 0.951310, 3), abs=1e-6)
    assert a.inside and not by[("mean", "success")].inside           # 0.97 lies above 0.951
    assert by[("a", "collided")].inside                              # no spread: the point 0.1, and 0.1 again
    assert replication.coverage(rows, "seeds") == (3, 4)
    # With 2 new seeds the interval widens: 0.6 ± 4.302653 · 0.1 · √(1/3 + 1/2) = ± 0.392777.
    two = replication.rows(FIRST, {"seeds": _bench([3, 4], {"a": {3: 0.9, 4: 0.9}, "mean": {3: 0.9, 4: 0.9}})}, 0.95)
    assert two[0].pred_hi == pytest.approx(0.992777, abs=1e-6)
    md = replication.markdown(rows, [0, 1, 2], {"seeds": "new seeds"}, 0.95)
    assert "| seeds | new seeds | 1 / 2 | 2 / 2 | 3 / 4 | 75% ❌ |" in md
    assert "| seeds | `irl_risk` | mean | replay | success | 0.600 | [0.249, 0.951] | 0.970 |" in md
    data = replication.to_json(rows, {"seeds": "new seeds"})["replicas"]["seeds"]
    assert data["coverage"] == 0.75 and data["missed"][0]["fold"] == "mean"
    with pytest.raises(InputError, match="replica seeds: no success of irl_risk on a against the replay crowd"):
        replication.rows(FIRST, {"seeds": _bench([3, 4], {"b": {3: 0.9, 4: 0.9}, "mean": {3: 1.0, 4: 1.0}})}, 0.95)


def test_every_crowd_of_the_benchmark_is_replicated():
    # The benchmark also runs against the reactive crowd (benchmark.json's "crowds"): its rows count as well.
    first = {**FIRST, "crowds": {"reactive": _bench([0, 1, 2], {"a": {0: 0.8, 1: 0.9, 2: 1.0},
                                                               "mean": {0: 0.8, 1: 0.9, 2: 1.0}})}}
    rep = {**_bench([3, 4, 5], {"a": dict.fromkeys([3, 4, 5], 0.6), "mean": dict.fromkeys([3, 4, 5], 0.6)}),
           "crowds": {"reactive": _bench([3, 4, 5], {"a": dict.fromkeys([3, 4, 5], 0.3),
                                                      "mean": dict.fromkeys([3, 4, 5], 0.3)})}}
    rows = replication.rows(first, {"seeds": rep}, 0.95)
    assert [(r.crowd, r.metric, r.fold) for r in rows][:1] == [("replay", "success", "a")] and len(rows) == 8
    missed = [(r.crowd, r.fold) for r in rows if not r.inside]
    assert missed == [("reactive", "a"), ("reactive", "mean")]     # 0.3 is far below 0.9 ± 0.35
    with pytest.raises(InputError, match="replica seeds: no results against the reactive crowd"):
        replication.rows(first, {"seeds": _bench([3, 4, 5], {"a": dict.fromkeys([3, 4, 5], 0.6),
                                                              "mean": dict.fromkeys([3, 4, 5], 0.6)})}, 0.95)


def test_the_seed_replica_needs_two_new_seeds():
    assert replicate.replica_seeds([0, 1, 2, 3, 4]) == [5, 6, 7, 8, 9]
    assert replicate.replica_seeds([0, 1, 2], [10, 11]) == [10, 11]
    with pytest.raises(InputError, match=r"overlap the first run's benchmark.seeds \[0, 1, 2\] at \[2\]"):
        replicate.replica_seeds([0, 1, 2], [2, 3, 4])
    with pytest.raises(InputError, match="need at least 2 distinct seeds"):
        replicate.replica_seeds([0, 1, 2], [7])


def _git(args: list[str], cwd: Path) -> None:
    subprocess.run(["git", "-c", "user.email=t@t", "-c", "user.name=t", *args], cwd=cwd, check=True,
                   capture_output=True)


def test_replicate_clones_head_sets_each_replicas_change_and_reports(tmp_path):
    repo = tmp_path / "repo"
    (repo / "reports").mkdir(parents=True)
    lines = (REPO / "params.yaml").read_text().splitlines(keepends=True)
    (repo / "params.yaml").write_text("".join(set_value(lines, ("benchmark", "seeds"), [0, 1, 2], REPO)))
    (repo / ".gitignore").write_text("/reports/\n/replicas/\n")
    _git(["init", "-q"], repo)
    _git(["add", "-A"], repo)
    _git(["commit", "-qm", "x"], repo)
    params = load_params(repo / "params.yaml")
    with pytest.raises(InputError, match=r"reports/benchmark.json: not found; run `make benchmark` first"):
        replicate.run(params, repo=repo, out=repo / "reports")
    (repo / "reports/benchmark.json").write_text(json.dumps(FIRST))
    seen = {}

    def fake(where: Path, env: dict) -> None:         # stands in for the replica's `socialnav repro bench_report`
        raw = yaml.safe_load((where / "params.yaml").read_text())
        seen[where.name] = (raw["benchmark"]["seeds"], env.get("SOCIALNAV_FLOAT_PATH"), env["PYTHONPATH"])
        seeds = raw["benchmark"]["seeds"]
        (where / "reports").mkdir(exist_ok=True)
        value = 0.62 if where.name == "seeds" else 2.0      # the native replica lands far outside
        (where / "reports/benchmark.json").write_text(json.dumps(
            _bench(seeds, {"a": dict.fromkeys(seeds, value), "mean": dict.fromkeys(seeds, value)})))

    got = replicate.run(params, repo=repo, out=repo / "reports", run_benchmark=fake)
    assert seen["seeds"][:2] == ([3, 4, 5], None) and seen["native"][:2] == ([0, 1, 2], "native")
    assert seen["seeds"][2].split(":")[0] == str((repo / "replicas/seeds").resolve())   # the clone's code first
    assert got == {"seeds": (4, 4), "native": (2, 4)}       # native: success outside, collided (0.1) inside
    assert (repo / "replicas/seeds/.git").is_dir()
    md = (repo / "reports/replication.md").read_text()
    assert "new seeds, disjoint from the first run's (3, 4, 5)" in md and "| native |" in md
    # A report from what the replicas wrote, without running them; an edited tracked file stops a run.
    assert replicate.run(params, repo=repo, out=repo / "reports", report_only=True) == got
    (repo / ".gitignore").write_text("changed\n")
    with pytest.raises(InputError, match=r"uncommitted changes in .gitignore: a replica is a clone of HEAD"):
        replicate.run(params, repo=repo, out=repo / "reports", run_benchmark=fake)
    with pytest.raises(InputError, match=r"replica\(s\) \['other'\]"):
        replicate.run(params, repo=repo, replicas=["other"])


def test_a_zero_width_interval_contains_its_value_to_float_rounding():
    # Seeds that all give one value: the replica's mean of the same value, summed in another order, is inside.
    iv = replication.seed_interval([0.14042323700731646] * 5, 0.95, (0.0, 1.0), n_new=5)
    assert iv.pred_lo == iv.pred_hi and iv.contains(0.14042323700731643) and not iv.contains(0.1405)
