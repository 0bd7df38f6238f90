"""`socialnav train-all`: the stale train stages in parallel, recorded in dvc.lock, retried after a kill.

A tiny copy of the repository (tests/pipeline/test_dvc_e2e.py's fixture shape): 2 methods × 2 seeds.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml

from tests.pipeline.test_dvc_e2e import BIN, _ran, _run, _tiny_params, tiny_repo  # noqa: F401 - fixture
from tests.support import same_run_bytes

TRAIN = {"methods": ["irl_risk", "rl_risk"], "seeds": [0, 1], "max_peds": 6}


@pytest.fixture(scope="module")
def matrix_repo(tiny_repo):  # noqa: F811 - the fixture imported above
    raw = _tiny_params()
    raw["train"].update(TRAIN)
    raw["irl"].update({"iterations": 3})
    (tiny_repo / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    _run(["git", "-c", "user.email=t@t", "-c", "user.name=t", "commit", "-qam", "matrix"], tiny_repo)
    _run(["dvc", "repro", "features"], tiny_repo)
    return tiny_repo


def _same_run(a: Path, b: Path) -> None:
    """Byte-identical run folders: every checkpoint, history.tsv and run.json (no timings in any of them)."""
    same_run_bytes(a, b, files=("history.tsv", "run.json"))


@pytest.mark.slow
def test_train_all_runs_the_stale_matrix_in_parallel_and_dvc_records_it(matrix_repo):
    root = matrix_repo
    out = _run(["socialnav", "train-all", "--workers", "2"], root)
    assert "4 of 4 train stage(s) stale; 2 worker(s)" in out
    for stage in ("train@irl_risk-0", "train@irl_risk-1", "train@rl_risk-0", "train@rl_risk-1"):
        assert f"{stage}: done in" in out
    lock = yaml.safe_load((root / "dvc.lock").read_text())["stages"]
    assert {"train@irl_risk-0", "train@rl_risk-1"} <= set(lock)
    assert "0 of 4 train stage(s) stale" in _run(["socialnav", "train-all"], root)
    ran = _ran(_run(["dvc", "repro"], root))
    assert "select@irl_risk" in ran and not {s for s in ran if s.startswith("train@")}, ran
    # Determinism across executors: the same run as `socialnav train` alone, sequentially.
    cmd = ["socialnav", "train", "--method", "irl_risk", "--seed", "1", "--scenes", "data/scenes",
           "--features", "data/features", "--out", str(root / "sequential")]
    _run(cmd, root)
    _same_run(root / "data/models/irl_risk/seeds/seed_1", root / "sequential")


@pytest.mark.slow
def test_a_killed_worker_is_retried_and_ends_as_an_uninterrupted_run(matrix_repo):
    root = matrix_repo
    raw = yaml.safe_load((root / "params.yaml").read_text())
    raw["irl"]["iterations"] = 6                      # stale again: every run extends from its checkpoint
    (root / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    proc = subprocess.Popen(["socialnav", "train-all", "--workers", "2"], cwd=root, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    target = root / "data/models/irl_risk/seeds/seed_0/checkpoints/iter_4.pt"
    deadline = time.time() + 300
    while not target.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert target.exists(), "the run never reached iteration 4"
    ps = subprocess.run(["pgrep", "-f", "socialnav train --method irl_risk --seed 0"], capture_output=True, text=True)
    pids = [int(p) for p in ps.stdout.split() if int(p) != os.getpid()]
    assert pids, "no worker process to kill"
    for pid in pids:
        os.kill(pid, signal.SIGKILL)
    out, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0, out
    assert "train@irl_risk-0: exit code" in out and "retrying" in out and "train@irl_risk-0: done in" in out
    _run(["socialnav", "train", "--method", "irl_risk", "--seed", "0", "--scenes", "data/scenes", "--features",
          "data/features", "--out", str(root / "uninterrupted")], root)
    _same_run(root / "data/models/irl_risk/seeds/seed_0", root / "uninterrupted")


@pytest.mark.slow
def test_models_pushed_to_the_default_remote_come_back_and_nothing_reruns(matrix_repo):
    root = matrix_repo
    _run(["dvc", "repro"], root)
    remote = (root / ".dvc" / "../../socialnav-dvc-remote").resolve()       # .dvc/config's default remote
    assert "remote" in _run(["dvc", "remote", "list"], root)
    _run(["dvc", "push"], root)
    assert remote.is_dir() and any(remote.rglob("*"))
    shutil.rmtree(root / "data" / "models")
    shutil.rmtree(root / ".dvc" / "cache")
    _run(["dvc", "pull"], root)
    assert (root / "data/models/irl_risk/selected.json").is_file()
    assert (root / "data/models/rl_risk/seeds/seed_1/history.tsv").is_file()
    ran = _ran(_run(["dvc", "repro"], root))
    assert not ran, f"after dvc pull, dvc repro reran {ran}"
