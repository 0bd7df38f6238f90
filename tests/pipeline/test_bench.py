"""`socialnav bench` prints every figure it promises (the figures themselves are not asserted: not a timed test)."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from pipeline.cli import app
from pipeline.tools.bench import STABLE_KEYS


def test_bench_env_prints_table_and_json(tmp_path, mirror, monkeypatch):
    monkeypatch.setenv("SOCIALNAV_DATA_MIRROR", str(mirror))
    out = tmp_path / "bench.json"
    result = CliRunner().invoke(app, ["bench", "--scenes", str(tmp_path / "none"), "--steps", "3", "--what", "env",
                                      "--json", str(out)])
    assert result.exit_code == 0, result.output
    figures = json.loads(out.read_text())
    assert figures["batch"] == 430 and figures["control_every"] == 10
    # The stable keys are always there; those of groups that did not run are null.
    assert set(STABLE_KEYS) <= set(figures)
    assert figures["decision_step_per_s"] > 0
    assert all(figures[k] is None for k in STABLE_KEYS if k != "decision_step_per_s")
    names = set(figures["details"]["agent_steps_per_s"])
    assert names == {"step", "step+risk", "step+risk_ext", "step+sam_gc", "step+vasquez_f1_gc", "step+vasquez_f3_gc",
                     "step+risk_ttc",
                     "step_decision+risk", "step_decision+risk+new_high", "step_decision+risk+any_change"}
    assert all(v > 0 for v in figures["details"]["agent_steps_per_s"].values())
    assert "decision_step_per_s" in result.output and "step+risk" in result.output
    # --against an earlier file prints the ratio of each figure to it.
    old = {**figures, "decision_step_per_s": figures["decision_step_per_s"] / 2}
    (tmp_path / "old.json").write_text(json.dumps(old))
    again = CliRunner().invoke(app, ["bench", "--scenes", str(tmp_path / "none"), "--steps", "3", "--what", "env",
                                     "--against", str(tmp_path / "old.json")])
    assert again.exit_code == 0 and "x as fast as" in again.output, again.output
    (tmp_path / "bad.json").write_text("[1, 2]")
    bad = CliRunner().invoke(app, ["bench", "--what", "env", "--against", str(tmp_path / "bad.json")])
    assert bad.exit_code == 2 and "expected a `socialnav bench --json` file" in bad.output


def test_bench_record_group_times_evaluation_with_and_without_recordings(tmp_path, mirror, monkeypatch):
    from pipeline.tools.bench import bench_record
    from socialnav.config import Params
    from socialnav.data.vsp import load_vsp_scene

    params = Params.model_validate({"eval": {"max_peds": 3, "drift_segments": [10], "bootstrap": 10}})
    scene = load_vsp_scene(mirror / "students001.vsp", "students001", params.data).scene
    figures = bench_record(scene, params)
    assert figures["files"] == 3 and figures["mean_kb"] > 1
    assert figures["on_s"] > 0 and figures["off_s"] > 0 and figures["ratio"] == figures["on_s"] / figures["off_s"]


def test_bench_unknown_group():
    result = CliRunner().invoke(app, ["bench", "--what", "gpu"])
    assert result.exit_code == 2 and "unknown bench group" in result.output


@pytest.mark.parametrize("group", ["a2c"])
def test_bench_training_group_on_a_small_scene(tmp_path, group, monkeypatch):
    import numpy as np

    from pipeline.tools.bench import bench_training
    from socialnav.config import Params
    from socialnav.data.synthetic import scene_from_tracks, straight_track

    rng = np.random.default_rng(0)
    scene = scene_from_tracks([straight_track(rng.uniform(0, 5, 2), rng.uniform(-1, 1, 2), 40) for _ in range(6)])
    params = Params.model_validate({"rl": {"n_steps": 2}, "irl": {"rl_updates_per_iter": 1}})
    figures = bench_training(scene, params, a2c=True, irl=True)
    assert figures["a2c_update_s"] > 0 and figures["irl_iteration_s"] > 0


@pytest.mark.parametrize("value, shown", [(0, "0"), ("fast", "'fast'"), (float("nan"), "nan"), (-3.0, "-3.0"),
                                          (True, "True")])
def test_against_figures_must_be_positive_numbers(tmp_path, value, shown):
    from pipeline.tools.bench import _read_against
    from socialnav.errors import InputError

    path = tmp_path / "old.json"
    path.write_text(json.dumps({"decision_step_per_s": value, "svf_pass_s": 0.5, "irl_iteration_s": None}))
    with pytest.raises(InputError, match=rf"expected each figure to be a positive number or null, got "
                                         rf"decision_step_per_s {shown}$"):
        _read_against(path)
    path.write_text(json.dumps({"decision_step_per_s": 10.0, "record": {"ratio": value}}))
    with pytest.raises(InputError, match=rf"got record.ratio {shown}$"):
        _read_against(path)
    path.write_text(json.dumps({"decision_step_per_s": 10.0, "svf_pass_s": None, "record": None}))
    assert _read_against(path)["decision_step_per_s"] == 10.0


def test_bench_pool_group_pools_the_first_fold_s_training_scenes(tmp_path, mirror):
    from pipeline.tools.bench import bench_pool
    from socialnav.artifacts import ScenesFolder
    from socialnav.config import Params
    from socialnav.data.vsp import load_vsp_scene
    from socialnav.demos.expert import training_gaps

    params = Params.model_validate({"benchmark": {"folds": {
        "z": {"test": ["crowds_zara01"], "train": ["crowds_zara02", "uni_examples"]},
        "u": {"test": ["uni_examples"], "train": ["crowds_zara01"]}}}})
    a, b = (load_vsp_scene(mirror / f"{name}.vsp", name, params.data).scene
            for name in ("crowds_zara02", "uni_examples"))
    for sc in (a, b):
        ScenesFolder(tmp_path / "scenes").save(sc)
    figures = bench_pool(params, tmp_path / "scenes")
    # The first fold's two training scenes back to back: every frame of both and the gap between, every pedestrian.
    assert figures["fold"] == "z" and figures["scenes"] == 2 and figures["pedestrians"] == a.n_peds + b.n_peds
    assert figures["frames"] > a.n_frames + b.n_frames
    assert figures["present_cells"] == int(a.present.sum() + b.present.sum())
    assert figures["pool_s"] > 0 and figures["resident_mb"] == figures["resident_mb"]      # a number, not NaN
    # The gap is training's: the pooled scene is the one a fold's training process builds.
    assert figures["frames"] == a.n_frames + b.n_frames + training_gaps([a, b], params.env.horizon_factor)[0]


def test_bench_lock_times_both_writers_on_a_lock_of_the_given_size():
    from dvc.utils.serialize import loads_yaml

    from pipeline.tools.bench import _lock_entry, bench_lock
    from socialnav.lockfile import dumps

    figures = bench_lock(stages=30)
    assert figures["stages"] == 30 and figures["lock_commit_s"] > 0 and figures["dvc_dump_s"] > 0
    # An entry is shaped like a benchmark stage's (≈ 2 kB of dvc.lock), and DVC reads it back as written.
    entry = _lock_entry(7)
    assert 1500 < len(dumps(entry)) < 3000 and loads_yaml(dumps(entry)) == entry
