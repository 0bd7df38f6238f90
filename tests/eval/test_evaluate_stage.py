"""The evaluate stage end to end on a real scene (few pedestrians) and its input errors."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pandas as pd
import pytest
import torch

from pipeline import evaluate
from socialnav.artifacts import EPISODES_DIGEST_KEY, ScenesFolder, run_folder
from socialnav.config import Params
from socialnav.errors import InputError
from socialnav.eval.metrics import METRIC_COLUMNS, OUTCOMES, drift_columns
from socialnav.eval.shared import SHARED_COLUMNS
from socialnav.io import with_json_digest
from socialnav.rl.networks import PolicyNet, RewardNet
from tests.support import select_runs, write_trained_run

TINY = {"eval": {"max_peds": 12, "bootstrap": 50, "datasets": {"students001": ["students001"]}},
        "record": {"episodes": "sample", "per_dataset": 2}, "train": {"seeds": [0, 1]}}


@pytest.fixture(scope="module")
def scenes_dir(tmp_path_factory, real_scene_factory):
    d = tmp_path_factory.mktemp("scenes")
    ScenesFolder(d).save(real_scene_factory("students001"))
    return d


def test_ground_truth_evaluation(scenes_dir, tmp_path):
    params = Params(**TINY)
    m = evaluate.run(params, "ground_truth", "students001", scenes_dir, tmp_path / "out", recordings=None,
                     progress=False)
    ep = pd.read_parquet(tmp_path / "out" / "episodes.parquet")
    assert len(ep) == 12 and (ep["seed"] == 0).all() and ep["ped_id"].is_unique
    for col in ["method", "seed", "dataset", "scene", "ped_id", "outcome", "steps", "horizon",
                *METRIC_COLUMNS, *drift_columns(params.eval.drift_segments), *SHARED_COLUMNS]:
        assert col in ep.columns, col
    # Every contact is blamed on one party: an episode collided exactly when the agent or a pedestrian caused one.
    assert (ep["collided"] == (ep["collided_by_agent"] | ep["collided_by_pedestrian"])).all()
    assert (ep["spl"] <= 1.0).all() and (ep["spl"][~ep["success"]] == 0.0).all()
    assert np.nan_to_num(ep[["ade", "fde"]].to_numpy()).max() == pytest.approx(0.0, abs=1e-6)   # it is the human
    assert ep["ade"].notna().any()
    assert ep["goal_reached"].all() and set(ep["outcome"]) <= set(OUTCOMES)
    for s in params.eval.drift_segments:
        assert np.nan_to_num(ep[f"drift_{s}"]).max() == pytest.approx(0.0, abs=1e-6)
    on_disk = json.loads((tmp_path / "out" / "metrics.json").read_text())
    table = hashlib.sha256((tmp_path / "out" / "episodes.parquet").read_bytes()).hexdigest()
    assert on_disk == json.loads(json.dumps(with_json_digest({**m, EPISODES_DIGEST_KEY: table})))   # both digests
    assert on_disk["seeds"] == [0] and on_disk["n_episodes"] == 12
    assert set(SHARED_COLUMNS) | {"ade", "fde"} <= set(on_disk["metrics"])
    g = on_disk["metrics"]["goal_reached"]
    assert g["mean"] == 1.0 and g["boot_lo"] == g["boot_hi"] == 1.0 and g["seed_lo"] is None and g["n_seeds"] == 1


def _selection(tmp_path, iterations=(1, 1), best_seed=1):
    """Finished runs of seeds 0, 1 (small untrained nets) whose smallest SVF difference is at ``iterations``, the
    best at ``best_seed``, and their selected.json (as `socialnav select` writes it)."""
    runs = tmp_path / "models" / "irl_risk" / "seeds"
    for k, it in enumerate(iterations):
        svf = [1.0] * (max(iterations) + 2)
        svf[it] = 0.4 if k == best_seed else 0.5
        write_trained_run(runs, "irl_risk", k, svf)
    select_runs(runs, "irl_risk", list(range(len(iterations))), tmp_path / "selected.json")
    return tmp_path / "selected.json", runs


def test_learned_method_uses_selected_checkpoints_per_seed(scenes_dir, tmp_path, monkeypatch):
    import socialnav.rl.checkpoint as ck

    loaded = []

    def fake_load(path):
        loaded.append(path)
        torch.manual_seed(int(path.parent.parent.name.removeprefix("seed_")))
        return PolicyNet(66, 16), RewardNet(68, 8), {"feature_set": "risk"}

    monkeypatch.setattr(ck, "load_policy", fake_load)
    selection, runs = _selection(tmp_path, iterations=(3, 5))
    params = Params(**TINY)
    recorded = {}
    monkeypatch.setattr(evaluate, "_record", lambda folder, traces, scenes, episodes, params:
                        recorded.update(traces=traces, episodes=episodes))
    m = evaluate.run(params, "irl_risk", "students001", scenes_dir, tmp_path / "out", selection=selection, runs=runs,
                     recordings=tmp_path / "rec", progress=False)
    assert sorted(loaded) == [runs / "seed_0" / "checkpoints" / "iter_3.pt",
                              runs / "seed_1" / "checkpoints" / "iter_5.pt"]
    assert m["seeds"] == [0, 1] and m["n_rows"] == 24 and m["metrics"]["success"]["n_seeds"] == 2
    traces = recorded["traces"]
    assert {t.seed for t in traces} == {1} and 2 <= len(traces) <= 4          # the best seed's episodes
    assert all(t.reward is not None for t in traces)
    assert list(recorded["episodes"]["ped_id"]) == [t.ped_id for t in traces]


def test_recordings_are_written(scenes_dir, tmp_path):
    params = Params(**{**TINY, "eval": {**TINY["eval"], "max_peds": 3, "drift_segments": [10]}})
    evaluate.run(params, "potential_field", "students001", scenes_dir, tmp_path / "out", recordings=tmp_path / "rec",
                 progress=False)
    assert len(list((tmp_path / "rec").glob("*.rrd"))) >= 2


def test_input_errors(scenes_dir, tmp_path):
    params = Params(**TINY)
    with pytest.raises(InputError, match="students001"):
        evaluate.run(params, "ground_truth", "nowhere", scenes_dir, tmp_path / "o", progress=False)
    with pytest.raises(InputError, match="potential_field"):
        evaluate.run(params, "nope", "students001", scenes_dir, tmp_path / "o", progress=False)
    with pytest.raises(InputError, match="give --selection"):
        evaluate.run(params, "irl_risk", "students001", scenes_dir, tmp_path / "o", progress=False)
    with pytest.raises(InputError, match="selected.json: selection not found"):
        evaluate.run(params, "irl_risk", "students001", scenes_dir, tmp_path / "o",
                     selection=tmp_path / "selected.json", runs=tmp_path, progress=False)
    with pytest.raises(InputError, match="baseline: it takes no --selection"):
        evaluate.run(params, "orca", "students001", scenes_dir, tmp_path / "o", selection=tmp_path / "selected.json",
                     progress=False)
    with pytest.raises(InputError, match="scene file not found"):
        evaluate.run(params, "ground_truth", "students001", tmp_path / "empty", tmp_path / "o", progress=False)
    assert not (tmp_path / "o").exists()


def test_a_recordings_path_that_is_a_file_fails_before_the_work(scenes_dir, tmp_path, monkeypatch):
    rec = tmp_path / "rec.txt"
    rec.write_text("mine")
    monkeypatch.setattr(evaluate, "evaluate_method", lambda *a, **k: pytest.fail("the evaluation ran"))
    with pytest.raises(InputError, match=r"rec.txt: exists and is not a folder; expected the recordings folder"):
        evaluate.run(Params(**TINY), "ground_truth", "students001", scenes_dir, tmp_path / "o", recordings=rec,
                     progress=False)
    assert rec.read_text() == "mine"


def test_selection_errors_name_the_seed_and_the_checkpoint(scenes_dir, tmp_path):
    selection, runs = _selection(tmp_path)
    with pytest.raises(InputError, match=r"no selected iteration for seed\(s\) \[2\]"):
        evaluate.run(Params(**{**TINY, "train": {"seeds": [0, 2]}}), "irl_risk", "students001", scenes_dir,
                     tmp_path / "o", selection=selection, runs=runs, progress=False)
    run_folder(runs, 1).checkpoint(1).unlink()
    with pytest.raises(InputError, match=r"seed_1/checkpoints/iter_1\.pt: checkpoint of iteration 1 not found"):
        evaluate.run(Params(**TINY), "irl_risk", "students001", scenes_dir, tmp_path / "o", selection=selection,
                     runs=runs, progress=False)
    with pytest.raises(InputError, match="selection of method 'irl_risk', expected 'rl_risk'"):
        evaluate.run(Params(**TINY), "rl_risk", "students001", scenes_dir, tmp_path / "o", selection=selection,
                     runs=runs, progress=False)
    assert not (tmp_path / "o").exists()


def test_record_seeds_keeps_the_recordings_of_those_seeds_only(scenes_dir, tmp_path, monkeypatch):
    # record.episodes all + record.seeds [1]: every episode of seed 1 has a recording, seed 0 none; both are
    # in episodes.parquet and metrics.json.
    import socialnav.rl.checkpoint as ck

    def fake_load(path):
        torch.manual_seed(int(path.parent.parent.name.removeprefix("seed_")))
        return PolicyNet(66, 16), RewardNet(68, 8), {"feature_set": "risk"}

    monkeypatch.setattr(ck, "load_policy", fake_load)
    selection, runs = _selection(tmp_path, iterations=(3, 5))
    params = Params(**{**TINY, "eval": {**TINY["eval"], "max_peds": 4, "drift_segments": [10]},
                       "record": {"episodes": "all", "seeds": [1]}})
    m = evaluate.run(params, "irl_risk", "students001", scenes_dir, tmp_path / "out", selection=selection,
                     runs=runs, recordings=tmp_path / "rec", progress=False)
    assert m["n_rows"] == 8
    index = pd.read_parquet(tmp_path / "rec" / "index.parquet")
    assert len(index) == 4 and set(index["seed"]) == {1} and len(list((tmp_path / "rec").glob("*.rrd"))) == 4


def test_a_comparison_against_the_reactive_crowd_has_outcomes_only_and_fewer_contacts(scenes_dir, tmp_path):
    # straight_to_goal walks through whoever is in its way: a crowd that steps round it touches it less often.
    # (That a crowd which never meets the agent is the replay to the bit: tests/eval/test_reactive_crowd.py.)
    params = Params(**TINY)
    evaluate.run(params, "straight_to_goal", "students001", scenes_dir, tmp_path / "main", progress=False)
    m = evaluate.run(params, "straight_to_goal", "students001", scenes_dir, tmp_path / "main" / "crowd_reactive",
                     crowd="reactive", progress=False)
    main = pd.read_parquet(tmp_path / "main" / "episodes.parquet")
    react = pd.read_parquet(tmp_path / "main" / "crowd_reactive" / "episodes.parquet")
    assert list(react["ped_id"]) == list(main["ped_id"])
    assert not [c for c in react.columns if c.startswith("drift") or c in ("ade", "fde")]   # outcomes only
    assert not [k for k in m["metrics"] if k.startswith("drift")]
    assert react["collisions"].sum() < main["collisions"].sum()
    assert main["collided"].any() and react["collided"].mean() < main["collided"].mean()
    assert m["metrics"]["collided"]["mean"] == pytest.approx(react["collided"].mean())
    # The main evaluation's files are untouched by the comparison written inside its folder.
    assert evaluate.run(params, "straight_to_goal", "students001", scenes_dir, tmp_path / "again",
                        progress=False)["metrics"]["collided"] == json.loads(
        (tmp_path / "main" / "metrics.json").read_text())["metrics"]["collided"]


def test_a_comparison_refuses_recordings_and_an_unknown_crowd(scenes_dir, tmp_path):
    params = Params(**TINY)
    with pytest.raises(InputError, match="records nothing: leave out --recordings"):
        evaluate.run(params, "ground_truth", "students001", scenes_dir, tmp_path / "o", crowd="reactive",
                     recordings=tmp_path / "rec", progress=False)
    with pytest.raises(InputError, match=r"--crowd 'reacitve': expected one of \['replay', 'reactive'\]"):
        evaluate.run(params, "ground_truth", "students001", scenes_dir, tmp_path / "o", crowd="reacitve",
                     progress=False)
    assert not (tmp_path / "o").exists() and not (tmp_path / "rec").exists()


def test_a_baseline_evaluation_never_imports_torch(scenes_dir, tmp_path):
    """torch's import is most of a short baseline stage's time, and no baseline needs it: the stage runs numpy
    alone, the float path checked for numpy (there are about a hundred such stages in a full run)."""
    import subprocess
    import sys

    code = ("import sys; import socialnav; from pathlib import Path; from pipeline import evaluate; "
            "from socialnav.config import Params; "
            f"p = Params(**{TINY!r}); "
            "assert 'torch' not in sys.modules, 'imported with the stage'; "
            "[evaluate.run(p, m, 'students001', Path(sys.argv[1]), Path(sys.argv[2]) / (m + str(c)), progress=False, "
            " crowd=c) for m in ('potential_field_k10', 'orca') for c in (None, 'reactive')]; "
            "print('torch' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code, str(scenes_dir), str(tmp_path)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.strip().splitlines()[-1] == "False", proc.stdout
    assert (tmp_path / "orcareactive" / "metrics.json").exists()
