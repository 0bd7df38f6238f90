"""Training state (issue 13): damaged checkpoints are refused, divergence stops at once, one writer per
run folder, and identical runs write identical bytes.

A tiny `socialnav train` (6 students003 pedestrians, 2 iterations, 32 hidden units) through the CLI.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest
import torch
import yaml
from typer.testing import CliRunner

from pipeline.cli import app
from socialnav.artifacts import RunFolder, TrainTimings
from socialnav.config import Params
from socialnav.io import sha256_file
from tests.support import error_line, write_stage_inputs

TINY = {"train": {"max_peds": 6, "seeds": [0], "methods": ["irl_risk"]},
        "irl": {"iterations": 2, "rl_updates_per_iter": 2, "reward_hidden": 32},
        "rl": {"hidden": 32, "n_steps": 4}}


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, mirror):
    """A parsed students003 scene, its risk expert (first 6 pedestrians) and a tiny params.yaml."""
    from socialnav.data.vsp import load_vsp_scene

    root = tmp_path_factory.mktemp("training_state")
    params = Params.model_validate(TINY)
    write_stage_inputs(root, load_vsp_scene(mirror / "students003.vsp", "students003", params.data).scene, params, 6)
    _params(root, TINY)
    return root


def _params(root, raw: dict, name: str = "params.yaml"):
    (root / name).write_text(yaml.safe_dump(raw))
    return root / name


def _train(root, out, params="params.yaml", timings=None):
    args = ["train", "--method", "irl_risk", "--seed", "0", "--scenes", root / "scenes", "--features",
            root / "features", "--out", out, "--params", root / params]
    if timings is not None:
        args += ["--timings", timings]
    return CliRunner().invoke(app, [str(a) for a in args], env={"NO_COLOR": "1"})


def _damage(path) -> None:
    """64 bytes of 0xFF in the middle of the file (what the issue did)."""
    data = bytearray(path.read_bytes())
    mid = len(data) // 2
    data[mid:mid + 64] = b"\xff" * 64
    path.write_bytes(bytes(data))


@pytest.fixture(scope="module")
def trained(inputs):
    """One finished tiny run (iterations 0..2) with its timings file."""
    out = inputs / "runs" / "a"
    r = _train(inputs, out, timings=inputs / "timings" / "a.json")
    assert r.exit_code == 0, r.output
    return out


def test_identical_runs_and_a_resumed_run_write_identical_bytes(inputs, trained):
    b = inputs / "runs" / "b"
    assert _train(inputs, b).exit_code == 0
    cut = inputs / "runs" / "cut"                      # interrupted after iteration 1, then resumed
    raw = {**TINY, "irl": {**TINY["irl"], "iterations": 1}}
    _params(inputs, raw, "one.yaml")
    assert _train(inputs, cut, params="one.yaml", timings=inputs / "timings" / "cut.json").exit_code == 0
    assert _train(inputs, cut, timings=inputs / "timings" / "cut.json").exit_code == 0
    files = ["checkpoints/iter_0.pt", "checkpoints/iter_1.pt", "checkpoints/iter_2.pt", "history.tsv", "run.json"]
    for f in files:
        assert sha256_file(trained / f) == sha256_file(b / f) == sha256_file(cut / f), f
    assert "wall_s" not in (trained / "history.tsv").read_text() and "timing" not in (trained / "run.json").read_text()
    timings = TrainTimings(inputs / "timings" / "cut.json").read()          # the timings went here instead
    assert sorted(timings["iterations_s"]) == ["0", "1", "2"] and len(timings["processes"]) == 2
    assert [p["resumed_from"] for p in timings["processes"]] == [None, 1]


def test_a_damaged_last_checkpoint_is_refused_not_resumed(inputs, trained, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(trained, run)
    _damage(run / "checkpoints" / "iter_2.pt")
    _params(inputs, {**TINY, "irl": {**TINY["irl"], "iterations": 3}}, "three.yaml")
    line = error_line(_train(inputs, run, params="three.yaml"))
    assert "iter_2.pt: damaged checkpoint (" in line and "rerun `socialnav train`" in line
    assert not (run / "checkpoints" / "iter_3.pt").exists()


def test_a_damaged_middle_checkpoint_is_found_by_train_select_and_evaluate(inputs, trained, tmp_path):
    runs = tmp_path / "seeds"
    shutil.copytree(trained, runs / "seed_0")
    rows = RunFolder(runs / "seed_0").read_history()
    chosen = min(rows, key=lambda r: (r["svf_diff"], r["iteration"]))["iteration"]
    _damage(runs / "seed_0" / "checkpoints" / f"iter_{chosen}.pt")
    assert f"iter_{chosen}.pt: damaged checkpoint" in error_line(_train(inputs, runs / "seed_0"))
    r = CliRunner().invoke(app, ["select", "--method", "irl_risk", "--runs", str(runs), "--out",
                                 str(tmp_path / "selected.json"), "--params", str(inputs / "params.yaml")])
    assert f"iter_{chosen}.pt: damaged checkpoint" in error_line(r)
    assert not (tmp_path / "selected.json").exists()


def test_non_finite_params_are_refused_by_name(inputs, tmp_path):
    for section, key in (("rl", "lr"), ("irl", "reward_lr"), ("env", "horizon_factor"), ("rl", "horizon_s")):
        raw = {**TINY, section: {**TINY.get(section, {}), key: float("inf")}}
        r = CliRunner().invoke(app, ["validate", "--params", str(_params(tmp_path, raw))])
        assert r.exit_code == 2 and f"{section}.{key}: Input should be a finite number" in r.stderr, r.stderr


@pytest.mark.parametrize(("raw", "named"), [({}, "irl.reward_lr"), ({"irl": {"reward_l2": 50.0}}, "irl.reward_l2")])
def test_divergence_stops_training_at_the_first_non_finite_value(inputs, tmp_path, monkeypatch, raw, named):
    # Validate bounds the learning rates and weights (socialnav.config.MAX_LR, MAX_WEIGHT), so a NaN is put into the
    # reward net by hand: the check must stop the run, write no NaN model, and name the key set furthest above its
    # default (the learning rate when none is).
    from socialnav.irl.medirl import Medirl

    def poisoned(self, *args):
        with torch.no_grad():
            next(self.reward_net.parameters()).fill_(float("nan"))

    monkeypatch.setattr(Medirl, "reward_update", poisoned)
    _params(inputs, {**TINY, "irl": {**TINY.get("irl", {}), **raw.get("irl", {})}}, "poisoned.yaml")
    run = tmp_path / "run"
    line = error_line(_train(inputs, run, params="poisoned.yaml"))
    assert line.startswith("error: iteration 1: reward net weight ") and "is not finite" in line, line
    assert line.endswith(f"(lower {named}?)"), line
    assert list(RunFolder(run).checkpoints()) == [0]                       # no NaN model was written


def test_divergence_hint_names_the_key_furthest_above_its_default():
    from socialnav.config import AirlConfig, GailConfig, RlConfig
    from socialnav.training import POLICY_KEYS, hint, suspect

    assert hint(suspect("rl", RlConfig(), *POLICY_KEYS)) == "rl.lr"                  # all defaults: the rate
    assert hint(suspect("rl", RlConfig(entropy_coef=5.0), *POLICY_KEYS)) == "rl.entropy_coef"   # 500x its default
    assert hint(suspect("gail", GailConfig(disc_l2=1e3), "disc_lr", "disc_l2")) == "gail.disc_l2"
    assert hint(suspect("gail", GailConfig(disc_lr=1.0, disc_l2=50.0), "disc_lr", "disc_l2")) == "gail.disc_lr"
    assert hint(suspect("rl", RlConfig(lr=0.01), *POLICY_KEYS),                      # 10x against 1000x
                suspect("airl", AirlConfig(entropy_weight=100.0), "entropy_weight")) == "airl.entropy_weight"


def test_a_second_run_into_a_locked_run_folder_fails_at_once_naming_the_holder(inputs, tmp_path):
    run = RunFolder(tmp_path / "run")
    with run.lock():
        t0 = time.perf_counter()
        line = error_line(_train(inputs, run.path))
        assert time.perf_counter() - t0 < 30
    assert f"another training run (PID {os.getpid()}) is writing this run folder" in line
    assert not run.checkpoints()


def test_the_lock_dies_with_its_holder(tmp_path):
    code = ("import sys, time; from pathlib import Path; from socialnav.artifacts import RunFolder\n"
            "with RunFolder(Path(sys.argv[1])).lock():\n    print('locked', flush=True); time.sleep(120)\n")
    proc = subprocess.Popen([sys.executable, "-c", code, str(tmp_path / "run")], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "locked"
        from socialnav.errors import InputError

        with pytest.raises(InputError, match=rf"PID {proc.pid}\)"), RunFolder(tmp_path / "run").lock():
            pass
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    with RunFolder(tmp_path / "run").lock():      # kill -9 released it: a resume is never blocked
        pass
