"""A tiny run of the evaluate stages with the default `record.episodes: all` and the scene layer: a
recording for every episode row, every file valid, and `socialnav view` opening them (command,
filters, the report's links, a headless screenshot of two methods overlaid on one students001
pedestrian when a Vulkan driver is installed)."""

from __future__ import annotations

import glob
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from typer.testing import CliRunner

from pipeline import evaluate, record
from pipeline.cli import app
from pipeline.tools import view
from socialnav.artifacts import ScenesFolder, recordings_folder, scene_layer_path
from socialnav.config import Params
from socialnav.errors import InputError
from socialnav.rl.networks import PolicyNet, RewardNet
from socialnav.viz.layout import METHOD_COLOURS
from socialnav.viz.rrd import rerun_env
from tests.support import select_runs, write_trained_run

RERUN = Path(sys.executable).parent / "rerun"
KEYS = ["method", "dataset", "seed", "scene", "ped_id"]
METHODS = ("irl_risk", "orca", "ground_truth")
TINY = {"eval": {"max_peds": 3, "bootstrap": 20, "drift_segments": [10], "datasets": {"students001": ["students001"]}},
        "train": {"seeds": [0, 1]}}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory, real_scene_factory):
    """students001, first 3 pedestrians: irl_risk (2 seeds, random nets), orca, ground_truth; the scene layer."""
    root = tmp_path_factory.mktemp("tiny")
    scenes = root / "scenes"
    ScenesFolder(scenes).save(real_scene_factory("students001"))
    params = Params(**TINY)
    assert params.record.episodes == "all"           # the default
    runs = root / "models" / "irl_risk" / "seeds"
    for k in (0, 1):
        write_trained_run(runs, "irl_risk", k, [1.0, 0.5])     # iteration 1 selected; load_policy is replaced below
    select_runs(runs, "irl_risk", [0, 1], root / "selected.json")

    def fake_load(path):
        torch.manual_seed(int(path.parent.parent.name.removeprefix("seed_")))
        return PolicyNet(66, 16), RewardNet(68, 8), {"feature_set": "risk"}

    mp = pytest.MonkeyPatch()
    import socialnav.rl.checkpoint as ck

    mp.setattr(ck, "load_policy", fake_load)
    try:
        for method in METHODS:
            learned = method == "irl_risk"
            evaluate.run(params, method, "students001", scenes, root / "eval" / method / "students001",
                         selection=root / "selected.json" if learned else None, runs=runs if learned else None,
                         recordings=root / "rec" / method / "students001", progress=False)
    finally:
        mp.undo()
    record.scene_layers(params, "students001", scenes, root / "rec" / "scenes" / "students001")
    return root, params


def test_every_episode_row_has_a_valid_recording(tiny_run):
    root, _ = tiny_run
    files = []
    for method in METHODS:
        episodes = pd.read_parquet(root / "eval" / method / "students001" / "episodes.parquet")
        index = recordings_folder(root / "rec", method, "students001").read_index()
        assert len(episodes) == (6 if method == "irl_risk" else 3)         # 3 pedestrians x seeds
        joined = episodes[KEYS].merge(index, on=KEYS, how="left", validate="one_to_one")
        assert joined["file"].notna().all() and len(index) == len(episodes), method
        assert all(Path(p).is_file() for p in index["path"])
        files += [str(p) for p in index["path"]]
    layer = scene_layer_path(root / "rec", "students001", "students001")
    res = subprocess.run([str(RERUN), "rrd", "verify", str(layer), *files], capture_output=True, text=True,
                         timeout=120, env=rerun_env())
    assert res.returncode == 0, res.stderr[-2000:]
    assert f"{len(files) + 1} files verified" in res.stdout + res.stderr


def test_view_finds_the_files_and_prints_the_command(tiny_run, tmp_path):
    root, params = tiny_run
    files, rows = view.prepare(root / "rec", "students001", 2, layout_dir=tmp_path)
    assert [(r.method, r.seed) for r in rows.itertuples()] == [("irl_risk", 0), ("irl_risk", 1), ("orca", 0),
                                                             ("ground_truth", 0)]
    # Layout file first (its blueprint lays the pooled recording out), then the crowd, then the episodes.
    assert files[0] == tmp_path / "students001__students001__ped2.rrd" and files[0].is_file()
    assert files[1] == scene_layer_path(root / "rec", "students001", "students001")
    assert files[2:] == [Path(p) for p in rows["path"]]
    _, rows = view.prepare(root / "rec", "students001", 2, methods=["orca", "irl_risk"], seed=1, layout_dir=tmp_path)
    assert [(r.method, r.seed) for r in rows.itertuples()] == [("irl_risk", 1), ("orca", 0)]
    res = CliRunner().invoke(app, ["view", "--dataset", "students001", "--ped", "2", "--method", "orca",
                                   "--recordings", str(root / "rec"), "--print"])
    assert res.exit_code == 0, res.output
    env, *cmd = shlex.split(res.output.strip().splitlines()[-1])
    assert env == "CI=1"                          # what the project runs: Rerun's analytics off
    assert Path(cmd[0]).name == "rerun" and cmd[1:3] == ["--bind", "127.0.0.1"]
    assert cmd[-1].endswith("orca__students001__seed0__students001__ped2.rrd") and len(cmd) == 6
    for dataset, args, message in [("students001", ["--ped", "99"], "no recorded episode of pedestrian 99"),
                                   ("students001", ["--ped", "2", "--method", "nope"], "unknown method"),
                                   ("nowhere", ["--ped", "2"], "unknown dataset 'nowhere'")]:
        res = CliRunner().invoke(app, ["view", "--dataset", dataset, *args, "--recordings", str(root / "rec"),
                                       "--print"])
        assert res.exit_code == 2 and message in res.output, (args, res.output)


def test_a_pedestrian_id_in_two_scenes_needs_the_scene(tmp_path):
    folder = recordings_folder(tmp_path, "orca", "zara")
    folder.path.mkdir(parents=True)
    pd.DataFrame({"file": ["a.rrd", "b.rrd"], "method": "orca", "dataset": "zara", "seed": 0,
                  "scene": ["crowds_zara01", "crowds_zara02"], "ped_id": 7}).pipe(folder.write_index)
    with pytest.raises(InputError, match="several scenes.*--scene"):
        view.find_episodes(tmp_path, "zara", 7)
    assert view.find_episodes(tmp_path, "zara", 7, scene="crowds_zara02")["file"].tolist() == ["b.rrd"]


def test_the_reports_commands_open_their_recordings(tiny_run):
    from socialnav.report.markdown import view_command

    root, _ = tiny_run
    index = recordings_folder(root / "rec", "irl_risk", "students001").read_index()
    row = index.iloc[0].copy()
    cmd = view_command(row)
    assert cmd.startswith(f"socialnav view --dataset students001 --ped {row['ped_id']} --method irl_risk "
                          f"--seed {row['seed']}")
    res = CliRunner().invoke(app, [*shlex.split(cmd)[1:], "--print"])
    assert res.exit_code == 0, (cmd, res.output)
    assert shlex.split(res.output.strip().splitlines()[-1])[-1] == str(row["path"])


def _vulkan_driver() -> bool:
    return bool(glob.glob("/usr/share/vulkan/icd.d/*.json") or glob.glob("/etc/vulkan/icd.d/*.json"))


@pytest.mark.skipif(not _vulkan_driver(), reason="no Vulkan driver for the headless viewer "
                    "(Debian: apt-get install mesa-vulkan-drivers)")
def test_screenshot_of_two_methods_overlaid(tiny_run, tmp_path):
    """The headless viewer draws irl_risk and orca on one students001 pedestrian, in its crowd.
    ``SOCIALNAV_SCREENSHOT=<path.png>`` keeps a copy."""
    root, params = tiny_run
    out = tmp_path / "overlay.png"
    assert view.run(params, "students001", 1, ["irl_risk", "orca"], 0, None, root / "rec", screenshot=out,
                    layout_dir=tmp_path) == 0
    from PIL import Image

    img = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert img.shape[0] >= 900 and img.shape[1] >= 1600
    for method in ("irl_risk", "orca"):        # each agent's colour is on screen (its path, heading, legend)
        colour = np.array(METHOD_COLOURS[method][:3])
        assert (np.abs(img - colour).sum(axis=2) < 40).sum() > 200, method
    if os.environ.get("SOCIALNAV_SCREENSHOT"):
        shutil.copy(out, os.environ["SOCIALNAV_SCREENSHOT"])
