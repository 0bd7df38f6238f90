"""socialnav.artifacts: the one layout, round trips of every reader/writer, and bad files named with their key."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import zipfile

import numpy as np
import pandas as pd
import pytest

from socialnav.artifacts import (
    EPISODES_DIGEST_KEY,
    HISTORY_COLUMNS,
    EvalFolder,
    EvalMetrics,
    MethodModels,
    RecordingsFolder,
    RunFolder,
    ScenesFolder,
    SeedChoice,
    Selection,
    eval_folder,
    recordings_folder,
)
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.errors import InputError
from socialnav.io import JSON_DIGEST_KEY, with_json_digest


def _row(k: int) -> dict:
    row = {c: 0.1 * k + i / 7 for i, c in enumerate(HISTORY_COLUMNS)}
    row["iteration"] = k
    row["solver_entropy"] = float("nan")
    return row


def test_the_layout_is_the_one_dvc_yaml_spells(tmp_path):
    trained = MethodModels(tmp_path / "models", "irl_risk")
    assert trained.runs == tmp_path / "models" / "irl_risk" / "seeds"
    assert trained.selection == tmp_path / "models" / "irl_risk" / "selected.json"
    run = trained.run(2)
    assert run.path == trained.runs / "seed_2"
    assert run.checkpoint(7) == run.path / "checkpoints" / "iter_7.pt"
    assert (run.history_path.name, run.summary_path.name) == ("history.tsv", "run.json")
    assert eval_folder(tmp_path, "orca", "zara").metrics_path == tmp_path / "orca" / "zara" / "metrics.json"
    assert recordings_folder(tmp_path, "orca", "zara").index_path == tmp_path / "orca" / "zara" / "index.parquet"


def test_history_round_trip_is_exact(tmp_path):
    run = RunFolder(tmp_path)
    rows = [_row(k) for k in range(3)]
    run.write_history(rows)
    back = run.read_history()
    assert [r["iteration"] for r in back] == [0, 1, 2]
    for a, b in zip(rows, back):
        for c in HISTORY_COLUMNS:
            assert (math.isnan(a[c]) and math.isnan(b[c])) if c == "solver_entropy" else a[c] == b[c]


def test_bad_history_names_the_file_and_line(tmp_path):
    run = RunFolder(tmp_path)
    with pytest.raises(InputError, match="not found"):
        run.read_history()
    run.history_path.write_text("iteration\tsvf_diff\n0\t1.0\n")
    with pytest.raises(InputError, match="lacks column"):
        run.read_history()
    run.write_history([_row(0)])
    run.history_path.write_text(run.history_path.read_text() + "1\tx\n")
    with pytest.raises(InputError, match=r"history.tsv:3"):
        run.read_history()


def test_checkpoints_are_listed_by_iteration_and_strays_ignored(tmp_path):
    run = RunFolder(tmp_path)
    run.checkpoints_dir.mkdir()
    for name in ("iter_10.pt", "iter_2.pt", "iter_x.pt", "notes.txt", ".iter_3.pt.tmp"):
        zipfile.ZipFile(run.checkpoints_dir / name, "w").close()
    assert list(run.checkpoints()) == [2, 10]
    assert run.existing_checkpoint(10) == run.checkpoint(10)
    run.checkpoint(2).write_bytes(b"")                      # a damaged one is found, not handed on
    with pytest.raises(InputError, match=r"iter_2\.pt: damaged checkpoint"):
        run.existing_checkpoint(2)
    with pytest.raises(InputError, match=r"iter_3\.pt: checkpoint of iteration 3 not found"):
        run.existing_checkpoint(3)
    assert RunFolder(tmp_path / "empty").checkpoints() == {}


def _selection() -> Selection:
    return Selection(method="irl_risk", select_by="goal_rate", best_seed=1,
                     seeds={0: SeedChoice(3, 1.25, 0.5, "a" * 64, "fp0"), 1: SeedChoice(0, 1.5, 0.75, "b" * 64, "fp1")})


def test_selection_round_trip_names_iterations_only(tmp_path):
    sel = _selection()
    sel.write(tmp_path / "selected.json")
    assert Selection.read(tmp_path / "selected.json", "irl_risk") == sel
    obj = json.loads((tmp_path / "selected.json").read_text())
    assert obj["seeds"]["0"] == {"iteration": 3, "svf_diff": 1.25, "goal_rate": 0.5, "checkpoint_sha256": "a" * 64,
                                 "fingerprint": "fp0"}
    assert with_json_digest(sel.to_json()) == obj                    # with its content digest (checked on read)


@pytest.mark.parametrize("edit, match", [
    (lambda o: o.pop("select_by"), "key 'select_by': expected str"),
    (lambda o: o.update(select_by="best"), "expected one of"),
    (lambda o: o.update(best_seed=5), r"'best_seed': 5 is not one of the seeds \[0, 1\]"),
    (lambda o: o.update(best_seed=True), "'best_seed': expected int"),
    (lambda o: o["seeds"]["0"].update(iteration="3"), r"seeds\['0'\]\.'iteration': expected int"),
    (lambda o: o["seeds"]["0"].update(iteration=-1), "expected >= 0"),
    (lambda o: o["seeds"]["1"].pop("goal_rate"), r"seeds\['1'\]\.'goal_rate'"),
    (lambda o: o["seeds"].update(x={}), r"seeds\['x'\]: expected an integer seed"),
    (lambda o: o.update(seeds={}), "at least one seed"),
    (lambda o: o.update(method="rl_risk"), "selection of method 'rl_risk', expected 'irl_risk'"),
    (lambda o: o["seeds"]["0"].pop("checkpoint_sha256"), r"seeds\['0'\]\.'checkpoint_sha256'"),
    (lambda o: o["seeds"]["0"].update(checkpoint_sha256="abc"), "expected a sha256"),
    (lambda o: o["seeds"]["1"].pop("fingerprint"), r"seeds\['1'\]\.'fingerprint'"),
    (lambda o: o["seeds"].update({"2": 5}), r"key seeds\['2'\]: expected an object \{iteration, .*\}, got 5"),
    (lambda o: o["seeds"]["0"].update(svf_diff=True), r"key seeds\['0'\]\.'svf_diff': expected int/float, got True"),
])
def test_bad_selection_names_the_file_and_key(tmp_path, edit, match):
    obj = _selection().to_json()
    edit(obj)
    path = tmp_path / "selected.json"
    path.write_text(json.dumps(with_json_digest(obj)))       # a bad writer: the content digest agrees
    with pytest.raises(InputError, match=match) as e:
        Selection.read(path, "irl_risk")
    assert str(path) in str(e.value)


def test_unreadable_json_is_named(tmp_path):
    path = tmp_path / "selected.json"
    with pytest.raises(InputError, match="selection not found; run `socialnav select --method irl_risk`"):
        Selection.read(path, "irl_risk")
    path.write_text('{"method": "irl_risk", ')
    with pytest.raises(InputError, match="not valid JSON"):
        Selection.read(path)
    path.write_text("[1, 2]")
    with pytest.raises(InputError, match="expected a JSON object, got list"):
        Selection.read(path)


def test_selection_checkpoints_come_from_the_runs_given(tmp_path):
    sel = _selection()
    for seed, choice in sel.seeds.items():
        path = MethodModels(tmp_path, "irl_risk").run(seed).checkpoint(choice.iteration)
        path.parent.mkdir(parents=True)
        zipfile.ZipFile(path, "w").close()
    runs = MethodModels(tmp_path, "irl_risk").runs
    assert sel.checkpoints(runs, [1, 0]) == {1: runs / "seed_1/checkpoints/iter_0.pt",
                                             0: runs / "seed_0/checkpoints/iter_3.pt"}
    with pytest.raises(InputError, match=r"no selected iteration for seed\(s\) \[4\]"):
        sel.checkpoints(runs, [0, 4])


def test_eval_folder_round_trip_and_bad_metrics(tmp_path):
    folder = EvalFolder(tmp_path / "eval")
    episodes = pd.DataFrame({"seed": [0, 0], "success": [True, False]})
    metrics = EvalMetrics(method="orca", dataset="zara", n_episodes=2, n_rows=2, seeds=(0,),
                          metrics={"success": {"mean": 0.5, "boot_lo": 0.0, "boot_hi": 1.0, "seed_lo": None,
                                               "seed_hi": None, "n_seeds": 1}})
    folder.write(episodes, metrics)
    assert folder.read_metrics() == metrics
    pd.testing.assert_frame_equal(folder.read_episodes(), episodes)
    obj = metrics.to_json()
    obj["metrics"]["success"] = 0.5
    folder.metrics_path.write_text(json.dumps(with_json_digest(obj)))    # a bad writer: the digest agrees
    with pytest.raises(InputError, match=r"metrics\['success'\]: expected an object"):
        folder.read_metrics()
    obj["metrics"], obj["seeds"] = {}, ["0"]
    folder.metrics_path.write_text(json.dumps(with_json_digest(obj)))
    with pytest.raises(InputError, match="'seeds': expected a list of integers"):
        folder.read_metrics()
    obj["seeds"], obj["n_rows"] = [0], True
    folder.metrics_path.write_text(json.dumps(with_json_digest(obj)))
    with pytest.raises(InputError, match=r"metrics.json: key 'n_rows': expected int, got True"):
        folder.read_metrics()
    del obj["n_rows"]
    folder.metrics_path.write_text(json.dumps(with_json_digest(obj)))
    with pytest.raises(InputError, match=r"metrics.json: key 'n_rows': expected int, got nothing \(missing\)"):
        folder.read_metrics()
    with pytest.raises(InputError, match="no episodes_sha256 .written by an older socialnav"):
        folder.read_episodes()                                 # a metrics.json without the table's digest
    metrics = EvalMetrics(method="orca", dataset="zara", n_episodes=2, n_rows=2, seeds=(0,),   # afresh: the edits
                          metrics={"success": {"mean": 0.5, "boot_lo": 0.0, "boot_hi": 1.0, "seed_lo": None,  # above
                                               "seed_hi": None, "n_seeds": 1}})          # shared its dicts
    folder.write(episodes, metrics)
    folder.episodes_path.write_bytes(b"PAR1 truncated")
    with pytest.raises(InputError, match="episodes.parquet: content does not match the episodes_sha256 of metrics"):
        folder.read_episodes()
    obj = {**metrics.to_json(), EPISODES_DIGEST_KEY: hashlib.sha256(b"PAR1 truncated").hexdigest()}
    folder.metrics_path.write_text(json.dumps(with_json_digest(obj)))  # a bad writer: every digest agrees
    with pytest.raises(InputError, match="episodes.parquet: cannot read"):
        folder.read_episodes()
    assert folder.read_metrics() == metrics                   # the table's digest is not one of the metrics


def test_recordings_index_paths_and_bad_index(tmp_path):
    folder = RecordingsFolder(tmp_path)
    assert folder.read_index() is None
    folder.write_index(pd.DataFrame({"file": ["a.rrd", "b.rrd"], "seed": [0, 1]}))
    idx = folder.read_index()
    assert list(idx["path"]) == [tmp_path / "a.rrd", tmp_path / "b.rrd"]
    folder.write_index(pd.DataFrame({"name": ["a.rrd"]}))
    with pytest.raises(InputError, match="expected a 'file' column"):
        folder.read_index()


def test_scenes_folder_round_trip_and_missing_scene(tmp_path):
    scene = scene_from_tracks([straight_track((0, 0), (1, 0), 30), straight_track((0, 3), (0.5, 0.2), 20)],
                              name="toy")
    folder = ScenesFolder(tmp_path)
    folder.save(scene)
    back = folder.load("toy")
    assert back.fps == scene.fps and np.array_equal(back.positions, scene.positions)
    assert folder.metadata("toy")["n_pedestrians"] == 2 and folder.metadata("other") is None
    with pytest.raises(InputError, match="other.parquet: scene file not found"):
        folder.load_all(["toy", "other"])


def test_an_edited_metrics_file_is_refused_naming_the_stage_that_rebuilds_it(tmp_path):
    folder = eval_folder(tmp_path, "potential_field", "students001")
    folder.path.mkdir(parents=True)
    metrics = EvalMetrics(method="potential_field", dataset="students001", n_episodes=2, n_rows=2, seeds=(0,),
                          metrics={"success": {"mean": 0.65, "boot_lo": 0.5, "boot_hi": 0.8, "seed_lo": None,
                                               "seed_hi": None, "n_seeds": 1}})
    folder.write(pd.DataFrame({"seed": [0, 0]}), metrics)
    text = folder.metrics_path.read_text()
    assert json.loads(text)[JSON_DIGEST_KEY] and folder.read_metrics() == metrics
    folder.metrics_path.write_text(text.replace("0.65", "0.999"))            # the probe's hand edit
    with pytest.raises(InputError) as e:
        folder.read_metrics()
    assert str(e.value) == (f"{folder.metrics_path}: content does not match its content_sha256 (damaged or edited); "
                            "rebuild it with `socialnav repro` (the dvc.yaml stage "
                            "evaluate_baseline@potential_field-students001; `dvc repro -f -s "
                            "evaluate_baseline@potential_field-students001` if DVC finds it up to date)")
    folder.metrics_path.write_text(json.dumps(metrics.to_json()))            # no digest at all
    with pytest.raises(InputError, match="no content_sha256"):
        folder.read_metrics()
    # Layout and whitespace do not count, only what the file parses to.
    folder.metrics_path.write_text(json.dumps(with_json_digest(metrics.to_json())))
    assert folder.read_metrics() == metrics


def test_a_flipped_bit_of_the_recordings_index_is_refused(tmp_path):
    folder = recordings_folder(tmp_path, "irl_risk", "zara")
    folder.path.mkdir(parents=True)
    folder.write_index(pd.DataFrame({"file": ["a.rrd", "b.rrd"], "ped_id": [18, 19]}))
    side = folder.index_path.with_name("index.parquet.sha256")
    assert side.read_text().split() == [sha256_of(folder.index_path), "index.parquet"]
    data = bytearray(folder.index_path.read_bytes())
    for byte in (4, len(data) // 2, len(data) - 9):                           # header, data pages, footer
        flipped = bytearray(data)
        flipped[byte] ^= 0x10
        folder.index_path.write_bytes(bytes(flipped))
        with pytest.raises(InputError, match=r"index.parquet: content does not match its digest in "
                                             r"index.parquet.sha256 .*evaluate_learned@irl_risk-zara"):
            folder.read_index()
    folder.index_path.write_bytes(bytes(data))
    assert list(folder.read_index()["ped_id"]) == [18, 19]
    side.unlink()
    with pytest.raises(InputError, match="no index.parquet.sha256 beside it"):
        folder.read_index()
    side.write_text("not a digest\n")
    with pytest.raises(InputError, match=r"index.parquet.sha256: expected '<sha256>  index.parquet'"):
        folder.read_index()


def sha256_of(path):
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def _run_json(**over) -> dict:
    return {"method": "irl_risk", "seed": 2, "feature_set": "risk", "scenes": ["students003"],
            "dims": {"features": 66, "state": 68}, "hidden": {"policy": 32, "reward": 16, "reward_output": "tanh"},
            "n_pedestrians": 12, "iterations": 3, "params": {"rl": {"lr": 0.001}}, "fingerprint": "abc", **over}


def test_run_json_is_a_checked_record_that_round_trips(tmp_path):
    from socialnav.artifacts import RunFolder, RunSummary

    run = RunFolder(tmp_path)
    run.write_summary(_run_json())
    summary = RunSummary.read(run.summary_path, "irl_risk", 2)
    assert (summary.iterations, summary.fingerprint, summary.hidden["reward_output"]) == (3, "abc", "tanh")
    assert summary.to_json() == _run_json()
    run.write_summary(summary)
    assert json.loads(run.summary_path.read_text()) == _run_json()
    with pytest.raises(dataclasses.FrozenInstanceError):
        summary.iterations = 4


@pytest.mark.parametrize(("edit", "match"), [
    ({"iterations": -1}, "key 'iterations': expected >= 0, got -1"),
    ({"iterations": True}, "key 'iterations': expected int, got True"),
    ({"fingerprint": 7}, "key 'fingerprint': expected str, got 7"),
    ({"dims": {"features": "66"}}, r"key dims\['features'\]: expected int"),
    ({"seed": 3}, "a run of seed 3, expected 2"),
    ({"method": "rl_risk"}, "a run of method 'rl_risk', expected 'irl_risk'"),
])
def test_a_bad_run_json_names_the_file_the_key_and_the_remedy(tmp_path, edit, match):
    from socialnav.artifacts import RunFolder, RunSummary

    run = RunFolder(tmp_path)
    run.write_summary(_run_json(**edit))
    with pytest.raises(InputError, match=match) as e:
        RunSummary.read(run.summary_path, "irl_risk", 2)
    assert str(e.value).startswith(str(run.summary_path)) and "rerun `socialnav train`" in str(e.value)
    run.write_summary({k: v for k, v in _run_json().items() if k != "params"})
    with pytest.raises(InputError, match="key 'params': expected dict, got nothing"):
        RunSummary.read(run.summary_path, "irl_risk", 2)
