"""Every intermediate is verified where it is read (issue 23, item 2): one ``error:`` line naming the file, exit 2.

- a scene parquet (in data/scenes and in a dataset's copy) carries its sha256 in ``<scene>.json``: one
  bit flipped, a value edited, or a json without the digest is refused by every stage that loads it;
  the json's ``fps`` must be ``data.fps``;
- a checkpoint must be what its path, ``run.json`` and ``selected.json`` say (method, seed, iteration,
  fingerprint, sha256); ``select`` refuses an incomplete or mixed run and takes the history rows from
  the checkpoints, refusing an edited ``history.tsv``;
- train refuses expert features that do not name the scene they were computed from.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from pipeline.cli import app
from socialnav.artifacts import RunFolder, ScenesFolder, run_folder
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.io import JSON_DIGEST_KEY, with_json_digest
from tests.support import error_line, write_trained_run

runner = CliRunner()
SCENE = "students003"


def _cli(*args):
    return runner.invoke(app, [str(a) for a in args], env={"NO_COLOR": "1"})


def _scene():
    tracks = [straight_track((0, 0), (1, 0), 40), straight_track((0, 3), (0.5, 0.2), 50),
              straight_track((5, 5), (-1, 0), 30)]
    return scene_from_tracks(tracks, starts=[0, 5, 10], name=SCENE)


@pytest.fixture
def tree(tmp_path) -> Path:
    """scenes/ (one tiny scene), datasets/tiny/ (its copy, made by `socialnav dataset`) and params.yaml."""
    ScenesFolder(tmp_path / "scenes").save(_scene())
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({
        "features": {"scenes": [SCENE], "sets": ["risk"]},
        "train": {"scenes": [SCENE], "seeds": [0, 1], "methods": ["irl_risk"]},
        "eval": {"datasets": {"tiny": [SCENE]}, "bootstrap": 20, "drift_segments": [10], "max_peds": 2},
        "record": {"episodes": "none"}}))
    r = _cli("dataset", "--name", "tiny", "--scenes", tmp_path / "scenes", "--out", tmp_path / "datasets" / "tiny",
             "--params", tmp_path / "params.yaml")
    assert r.exit_code == 0, r.output
    return tmp_path


def _evaluate(tree: Path, method: str = "straight_to_goal", **extra):
    args = ["evaluate", "--method", method, "--dataset", "tiny", "--scenes", tree / "datasets" / "tiny",
            "--out", tree / "out", "--params", tree / "params.yaml"]
    for key, value in extra.items():
        args += [f"--{key}", value]
    return _cli(*args)


def _features(tree: Path):
    return _cli("features", "-f", "risk", "--scenes", tree / "scenes", "--out", tree / "features" / "risk",
                "--params", tree / "params.yaml")


def _flip_a_bit(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


def _edit_a_value(path: Path) -> None:
    """A readable parquet with one position moved by 1 cm: only the recorded sha256 can tell."""
    table = pd.read_parquet(path)
    table.loc[5, "x"] += 0.01
    table.to_parquet(path, index=False)


# ----------------------------------------------------------------------------- scenes
@pytest.mark.parametrize("damage", [_flip_a_bit, _edit_a_value])
def test_a_damaged_dataset_copy_is_refused_by_evaluate(tree, damage):
    bad = ScenesFolder(tree / "datasets" / "tiny").parquet(SCENE)
    damage(bad)
    line = error_line(_evaluate(tree))
    assert line.startswith(f"error: {bad}: "), line
    assert not (tree / "out" / "episodes.parquet").exists()


def test_an_edited_scene_value_is_refused_by_features(tree):
    bad = ScenesFolder(tree / "scenes").parquet(SCENE)
    _edit_a_value(bad)
    line = error_line(_features(tree))
    assert line == (f"error: {bad}: sha256 differs from the one {SCENE}.json records (damaged or edited after "
                    "`socialnav parse`; rerun `socialnav parse`)"), line


def test_an_edited_fps_is_refused(tree):
    meta = ScenesFolder(tree / "datasets" / "tiny").metadata_path(SCENE)
    meta.write_text(json.dumps({**json.loads(meta.read_text()), "fps": 2.5}))
    line = error_line(_evaluate(tree))
    assert line.startswith(f"error: {meta}: key 'fps': 2.5, but data.fps is 25.0"), line


def test_a_scene_json_without_its_digest_is_refused(tree):
    meta = ScenesFolder(tree / "scenes").metadata_path(SCENE)
    obj = json.loads(meta.read_text())
    del obj["parquet_sha256"]
    meta.write_text(json.dumps(obj))
    assert f"error: {meta}: key 'parquet_sha256'" in error_line(_features(tree))


def test_train_refuses_features_that_do_not_name_their_scene(tree):
    from socialnav.io import read_npz, write_npz

    assert _features(tree).exit_code == 0
    npz = tree / "features" / "risk" / f"{SCENE}.npz"
    arrays = read_npz(npz)
    del arrays["scene_sha256"]
    write_npz(npz, arrays)
    line = error_line(_cli("train", "--method", "irl_risk", "--seed", "0", "--scenes", tree / "scenes", "--features",
                           tree / "features", "--out", tree / "run", "--params", tree / "params.yaml"))
    assert line.startswith(f"error: {npz}: records no sha256 of the scene"), line


# ----------------------------------------------------------------------------- runs, checkpoints, selection
@pytest.fixture
def runs(tree) -> Path:
    """Two finished irl_risk runs (seeds 0, 1; iterations 0..3, the smallest SVF difference at 2)."""
    folder = tree / "models" / "irl_risk" / "seeds"
    for seed in (0, 1):
        write_trained_run(folder, "irl_risk", seed, [1.92, 1.5, 1.2 + 0.1 * seed, 1.4])
    return folder


def _select(tree: Path, runs: Path):
    return _cli("select", "--method", "irl_risk", "--runs", runs, "--out", tree / "selected.json",
                "--params", tree / "params.yaml")


def _evaluate_learned(tree: Path, runs: Path):
    return _evaluate(tree, "irl_risk", selection=tree / "selected.json", runs=runs)


def test_a_consistent_run_is_selected_and_evaluated(tree, runs):
    assert _select(tree, runs).exit_code == 0
    sel = json.loads((tree / "selected.json").read_text())["seeds"]["0"]
    assert sel["iteration"] == 2 and len(sel["checkpoint_sha256"]) == 64 and sel["fingerprint"] == "test-run"
    r = _evaluate_learned(tree, runs)
    assert r.exit_code == 0, r.output


def test_a_checkpoint_copied_over_another_is_refused_by_select(tree, runs):
    ck = RunFolder(runs / "seed_0").checkpoint
    shutil.copyfile(ck(2), ck(0))
    line = error_line(_select(tree, runs))
    assert line.startswith(f"error: {ck(0)}: a checkpoint of iteration 2, expected 0"), line
    assert not (tree / "selected.json").exists()


def test_a_checkpoint_of_another_method_is_refused(tree, runs, tmp_path):
    write_trained_run(tmp_path / "rl", "rl_risk", 0, [1.0, 0.9, 0.8, 0.7])
    target = RunFolder(runs / "seed_0").checkpoint(1)
    shutil.copyfile(RunFolder(tmp_path / "rl" / "seed_0").checkpoint(1), target)
    line = error_line(_select(tree, runs))
    assert line.startswith(f"error: {target}: a checkpoint of method 'rl_risk', expected 'irl_risk'"), line


@pytest.mark.parametrize("edit", ["iteration", "svf_diff"])
def test_an_edited_selection_is_refused_by_evaluate(tree, runs, edit):
    assert _select(tree, runs).exit_code == 0
    path = tree / "selected.json"
    obj = json.loads(path.read_text())
    obj["seeds"]["0"][edit] = 1 if edit == "iteration" else 0.5
    path.write_text(json.dumps(obj))
    line = error_line(_evaluate_learned(tree, runs))             # the edit, under selected.json's own digest
    assert "selected.json: content does not match its content_sha256" in line, line
    obj.pop(JSON_DIGEST_KEY)
    path.write_text(json.dumps(with_json_digest(obj)))          # a bad writer: the digest agrees
    line = error_line(_evaluate_learned(tree, runs))
    expected = ("not the checkpoint selected.json chose" if edit == "iteration" else
                "seeds['0'].svf_diff 0.5 but checkpoint iter_2.pt carries")
    assert expected in line, line
    assert not (tree / "out" / "metrics.json").exists()


def test_a_checkpoint_replaced_after_select_is_refused_by_evaluate(tree, runs):
    assert _select(tree, runs).exit_code == 0
    write_trained_run(runs, "irl_risk", 1, [1.92, 1.5, 1.3, 1.4], fingerprint="retrained")
    line = error_line(_evaluate_learned(tree, runs))
    assert "seed_1/run.json: a run of another configuration" in line, line
    ck = RunFolder(runs / "seed_0").checkpoint
    shutil.copyfile(ck(3), ck(2))
    write_trained_run(runs, "irl_risk", 1, [1.92, 1.5, 1.3, 1.4])
    line = error_line(_evaluate_learned(tree, runs))
    assert line.startswith(f"error: {ck(2)}: not the checkpoint selected.json chose"), line


def test_an_edited_history_is_refused_naming_its_line(tree, runs):
    history = RunFolder(runs / "seed_1").history_path
    history.write_text(history.read_text().replace("1.92", "0.92"))
    line = error_line(_select(tree, runs))
    assert line.startswith(f"error: {history}:2: svf_diff 0.92 differs from the 1.92 that checkpoint iter_0.pt "
                           "carries"), line


def test_an_incomplete_run_is_refused(tree, runs):
    run = RunFolder(runs / "seed_0")
    run.checkpoint(3).unlink()                            # killed after iteration 2, the old run.json still there
    line = error_line(_select(tree, runs))
    assert "checkpoints of iterations [0, 1, 2] (3), but run.json says iterations 0..3: an interrupted" in line, line
    run.summary_path.unlink()
    line = error_line(_select(tree, runs))
    assert line.startswith(f"error: {run.summary_path}: not found: the training run did not finish"), line


def test_a_stale_run_json_is_refused(tree, runs):
    run = RunFolder(runs / "seed_0")
    run.write_summary({**json.loads(run.summary_path.read_text()), "fingerprint": "an-older-run"})
    line = error_line(_select(tree, runs))
    assert "a checkpoint of fingerprint 'test-run', expected 'an-older-run'" in line, line


def test_seeds_trained_with_other_params_are_a_mixed_method(tree, runs):
    run = RunFolder(runs / "seed_1")
    run.write_summary({**json.loads(run.summary_path.read_text()), "params": {"rl": {"lr": 0.5}}})
    line = error_line(_select(tree, runs))
    assert "seed_1/run.json: trained with other params.rl than seed 0" in line, line


def test_an_interrupted_training_leaves_no_run_json(tree, monkeypatch):
    """A resumed run killed part way: its run.json is gone until it finishes, so select refuses it."""
    from pipeline import train as stage
    from socialnav.config import load_params
    from socialnav.irl import medirl

    assert _features(tree).exit_code == 0
    params = load_params(tree / "params.yaml").model_copy(deep=True)
    raw = params.model_dump(mode="json", by_alias=True)
    raw["irl"].update(iterations=1, rl_updates_per_iter=1, reward_hidden=8)
    raw["rl"].update(hidden=8, n_steps=2)
    raw["train"].update(max_peds=2, seeds=[0])
    (tree / "tiny.yaml").write_text(yaml.safe_dump(raw))
    args = ["train", "--method", "irl_risk", "--seed", "0", "--scenes", tree / "scenes", "--features",
            tree / "features", "--out", run_folder(tree / "seeds", 0).path, "--params", tree / "tiny.yaml"]
    assert _cli(*args).exit_code == 0
    assert run_folder(tree / "seeds", 0).summary_path.is_file()
    raw["irl"]["iterations"] = 3
    (tree / "tiny.yaml").write_text(yaml.safe_dump(raw))
    real = medirl.Medirl.run_iteration

    def killed(self):
        if self.iteration >= 1:
            raise RuntimeError("killed")          # stands for SIGKILL after iteration 2's checkpoint
        return real(self)

    monkeypatch.setattr(medirl.Medirl, "run_iteration", killed)
    with pytest.raises(RuntimeError):
        stage.run(load_params(tree / "tiny.yaml"), method="irl_risk", seed=0, scenes=tree / "scenes",
                  features=tree / "features", out=run_folder(tree / "seeds", 0).path)
    assert not run_folder(tree / "seeds", 0).summary_path.exists()
    assert np.array_equal(list(run_folder(tree / "seeds", 0).checkpoints()), [0, 1])
    line = error_line(_cli("select", "--method", "irl_risk", "--runs", tree / "seeds", "--out", tree / "sel.json",
                           "--params", tree / "tiny.yaml"))
    assert "run.json: not found: the training run did not finish" in line, line
