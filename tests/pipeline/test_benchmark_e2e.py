"""End to end: `make benchmark`'s command (`socialnav repro bench_report`) on a two-fold tiny benchmark, in a copy of
the repo.

Checks the benchmark's report agrees with its evaluations (fold cells, the mean of fold means, the paired tests,
the collision floor), that an ETH scene runs through every stage, that the pool sample caps a fold's iterations,
that changing one fold's training scenes reruns that fold's stages and the report only, and that `make repro`'s
target (`report`) leaves the benchmark's stages alone.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pandas as pd
import pytest
import yaml

from socialnav.config import Params, default_registry
from tests.pipeline.test_dvc_e2e import _run, copy_repo

SCENES = ("students003", "students001", "seq_hotel", "uni_examples")
TINY = {
    "data": {"scenes": {n: s.model_dump() for n, s in default_registry().items() if n in SCENES}},
    "features": {"sets": ["risk"], "scenes": list(SCENES)},
    "irl": {"iterations": 2, "rl_updates_per_iter": 2},
    "rl": {"n_steps": 4},
    "train": {"methods": ["irl_risk"], "seeds": [0], "max_peds": 6},
    "eval": {"datasets": {"students001": ["students001"]}, "baselines": ["ground_truth"], "max_peds": 4,
             "bootstrap": 50, "drift_segments": [10]},
    "record": {"episodes": "none"},
    # f2 tests on ETH's hotel and trains on two pooled scenes (12 pedestrians), each iteration sampling 4 of them.
    "benchmark": {"folds": {"f1": {"test": ["students001"], "train": ["students003"]},
                            "f2": {"test": ["seq_hotel"], "train": ["students003", "students001"]}},
                  "methods": ["irl_risk"], "baselines": ["ground_truth"], "seeds": [0], "pool_sample": 4,
                  "budget": {"irl": 3}},   # the folds train 3 iterations, the main run's 2
}


def _done(output: str) -> set[str]:
    """The stages `socialnav repro` ran (its ``<stage>: done in`` lines)."""
    return set(re.findall(r"(\S+): done in", output))


@pytest.fixture(scope="module")
def bench_repo(tmp_path_factory, mirror) -> Path:
    raw = Params().model_dump(mode="json", by_alias=True)
    for section, values in TINY.items():
        raw[section].update(values)
    Params.model_validate(raw)   # the tiny set must itself be valid
    return copy_repo(tmp_path_factory.mktemp("bench"), raw, mirror)


@pytest.mark.slow
def test_tiny_benchmark(bench_repo: Path):
    root = bench_repo
    out = _run(["socialnav", "repro", "bench_report", "--workers", "1"], root)
    ran = _done(out)
    assert "bench_train@f2-irl_risk-0" in ran and "bench_report" in ran
    assert not {s for s in ran if s.startswith(("train@", "evaluate_", "compare_", "report"))}, ran   # no main run
    bench = json.loads((root / "reports/benchmark.json").read_text())
    assert bench["folds"] == ["f1", "f2"] and bench["methods"] == ["irl_risk", "ground_truth"]
    means = []
    for fold in ("f1", "f2"):
        ev = root / "data/benchmark_eval" / fold
        for method in ("irl_risk", "ground_truth"):
            episodes = pd.read_parquet(ev / method / "episodes.parquet")
            assert len(episodes) == 4 and set(episodes["dataset"]) == {fold}
            assert bench["metrics"]["success"][method][fold]["mean"] == pytest.approx(episodes["success"].mean())
            assert "drift_10" not in episodes.columns          # a fold's evaluation has no drift
        means.append(bench["metrics"]["success"]["irl_risk"][fold]["mean"])
        gt = pd.read_parquet(ev / "ground_truth" / "episodes.parquet")
        floor = [r for r in bench["floor"] if r["fold"] == fold]
        assert [(r["scene"], r["episodes"]) for r in floor] == [(gt["scene"].iloc[0], 4)]
        assert floor[0]["touching"] == pytest.approx(gt["collided"].mean())
    assert set(pd.read_parquet(root / "data/benchmark_eval/f2/irl_risk/episodes.parquet")["scene"]) == {"seq_hotel"}
    # Both protocols: every fold and method also against the reactive crowd (eval.compare_crowds), side by side.
    assert bench["crowd"] == "replay" and list(bench["crowds"]) == ["reactive"]
    for fold in ("f1", "f2"):
        for method in ("irl_risk", "ground_truth"):
            crowd = pd.read_parquet(root / "data/benchmark_eval" / fold / method / "crowd_reactive/episodes.parquet")
            assert len(crowd) == 4
            assert (bench["crowds"]["reactive"]["metrics"]["success"][method][fold]["mean"]
                    == pytest.approx(crowd["success"].mean()))
    assert bench["metrics"]["success"]["irl_risk"]["mean"]["mean"] == pytest.approx(sum(means) / 2)
    paired = bench["paired"]
    assert [(p["method"], p["metric"]) for p in paired][:3] == [("ground_truth", "success"),
                                                                ("ground_truth", "collided"),
                                                                ("ground_truth", "collided_by_agent")]
    assert all(p["n"] == 8 and p["p_holm"] >= p["p"] for p in paired)    # 2 folds x 4 pedestrians, one seed
    run_dir = root / "data/benchmark/f2/models/irl_risk/seeds/seed_0"
    run = json.loads((run_dir / "run.json").read_text())
    assert run["scenes"] == ["students003", "students001"] and run["n_pedestrians"] == 12   # the pool
    hist = pd.read_csv(run_dir / "history.tsv", sep="\t")
    assert ((hist["goal_rate"] * 4).round(9) % 1 == 0).all()               # each iteration's sample: 4 of them
    assert hist["iteration"].tolist() == [0, 1, 2, 3]                      # benchmark.budget's, not irl.iterations
    text = (root / "reports/benchmark.md").read_text()
    assert "| method | f1 | f2 | mean |" in text and "## Collision floor" in text
    assert (root / "reports/benchmark_summary.md").read_text().startswith(
        "| method | mean success | mean collided | mean deg/step | reactive: success | reactive: collided |")
    assert "## Against the reactive crowd" in text

    # One fold's training scenes: that fold's training and evaluation rerun, and the benchmark's report; nothing else.
    raw = yaml.safe_load((root / "params.yaml").read_text())
    raw["benchmark"]["folds"]["f1"]["train"] = ["students003", "uni_examples"]
    (root / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    again = _done(_run(["socialnav", "repro", "bench_report", "--workers", "1"], root))
    assert again == {"validate", "bench_method_params@f1", "bench_train@f1-irl_risk-0", "bench_select@f1-irl_risk",
                     "bench_evaluate_learned@f1-irl_risk", "bench_compare_learned@f1-irl_risk-reactive",
                     "bench_report"}, again
    run = json.loads((root / "data/benchmark/f1/models/irl_risk/seeds/seed_0/run.json").read_text())
    assert run["scenes"] == ["students003", "uni_examples"] and run["n_pedestrians"] == 12
    assert "0 of" in _run(["socialnav", "repro", "bench_report"], root)

    # make repro's target is the main run's report: none of the benchmark's stages is in it.
    planned = _run(["socialnav", "repro", "report", "--dry"], root)
    listed = set(re.findall(r"(?:stale|up to date)\s+(\S+)", planned))
    assert "report" in listed and "train@irl_risk-0" in listed and "features@risk" in listed
    assert not {s for s in listed if s.startswith("bench_")}, listed
