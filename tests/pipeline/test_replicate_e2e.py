"""End to end: `socialnav replicate` on a one-fold tiny benchmark, in a copy of the repo: the first run's
`socialnav repro bench_report`, then the seed replica in its clone (new seeds, this checkout's code), and the
report that checks the replica's means against the first run's prediction intervals."""

from __future__ import annotations

import json

import pandas as pd
import pytest
import yaml

from socialnav.config import Params, default_registry
from socialnav.report.seeds import seed_interval
from tests.pipeline.test_dvc_e2e import _run, copy_repo

SCENES = ("students003", "students001")
TINY = {
    "data": {"scenes": {n: s.model_dump() for n, s in default_registry().items() if n in SCENES}},
    "features": {"sets": ["risk"], "scenes": list(SCENES)},
    "irl": {"iterations": 1, "rl_updates_per_iter": 1},
    "rl": {"n_steps": 4},
    "train": {"methods": ["irl_risk"], "seeds": [0], "max_peds": 6},
    "eval": {"datasets": {"students001": ["students001"]}, "baselines": ["ground_truth"], "max_peds": 4,
             "bootstrap": 50, "drift_segments": [10], "compare_crowds": []},
    "record": {"episodes": "none"},
    "benchmark": {"folds": {"f1": {"test": ["students001"], "train": ["students003"]}},
                  "methods": ["irl_risk"], "baselines": ["ground_truth"], "seeds": [0, 1], "pool_sample": 4},
}


@pytest.mark.slow
def test_replicate_reruns_the_benchmark_on_new_seeds_and_checks_the_intervals(tmp_path_factory, mirror):
    raw = Params().model_dump(mode="json", by_alias=True)
    for section, values in TINY.items():
        raw[section].update(values)
    Params.model_validate(raw)
    root = copy_repo(tmp_path_factory.mktemp("replicate"), raw, mirror)
    _run(["socialnav", "repro", "bench_report", "--workers", "2"], root)
    with pytest.raises(AssertionError, match="overlap the first run's benchmark.seeds"):
        _run(["socialnav", "replicate", "--replica", "seeds", "--seeds", "1,2"], root)
    out = _run(["socialnav", "replicate", "--replica", "seeds"], root)
    replica = root / "replicas/seeds"
    assert yaml.safe_load((replica / "params.yaml").read_text())["benchmark"]["seeds"] == [2, 3]
    ran = {p.name for p in (replica / "data/benchmark/f1/models/irl_risk/seeds").iterdir()}
    assert ran == {"seed_2", "seed_3"}
    first = json.loads((root / "reports/benchmark.json").read_text())
    second = json.loads((replica / "reports/benchmark.json").read_text())
    assert second["seeds"] == [2, 3]
    episodes = pd.read_parquet(replica / "data/benchmark_eval/f1/irl_risk/episodes.parquet")
    assert sorted(episodes["seed"].unique()) == [2, 3]
    report = json.loads((root / "reports/replication.json").read_text())["replicas"]["seeds"]
    # The report's verdict for fold f1's success, redone from the two benchmark.json files.
    cell = first["metrics"]["success"]["irl_risk"]["f1"]
    iv = seed_interval(cell["per_seed"].values(), 0.95, (0.0, 1.0), n_new=2)
    mean = second["metrics"]["success"]["irl_risk"]["f1"]["mean"]
    missed = {(m["fold"], m["metric"]) for m in report["missed"]}
    assert (("f1", "success") in missed) == (not iv.pred_lo <= mean <= iv.pred_hi)
    assert report["rows"] == 4 and f"{report['inside']} of 4 learned rows" in out
    assert (root / "reports/replication.md").read_text().startswith("# Replication of the benchmark")
