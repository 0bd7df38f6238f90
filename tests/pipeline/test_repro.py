"""`socialnav repro`: every stale stage of dvc.yaml in dependency order on several workers, each recorded in
dvc.lock as it finishes, a failed stage retried once and stopping only its dependants, a killed worker resumed.

The runner's rules on a hand-made DVC project of shell stages (seconds), then the real pipeline on a tiny
copy of the repository (tests/pipeline/test_dvc_e2e.py's fixture shape): 2 methods × 2 seeds.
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

from pipeline.tools import repro
from socialnav.errors import InputError
from tests.pipeline.test_dvc_e2e import BIN, _ran, _run, _tiny_params, tiny_repo  # noqa: F401 - fixture
from tests.support import same_run_bytes

TRAIN = {"methods": ["irl_risk", "rl_risk"], "seeds": [0, 1], "max_peds": 6}


# A DVC project of shell stages: b checks that a is already in dvc.lock when it starts (recorded as it
# finished, not after the run), k kills itself the first time it runs, x always fails and y depends on it,
# z depends on nothing.
SHELL_STAGES = {
    "a": {"cmd": "mkdir -p out && echo a > out/a.txt", "outs": ["out/a.txt"]},
    "b": {"cmd": "grep -q '^  a:' dvc.lock && cat out/a.txt > out/b.txt", "deps": ["out/a.txt"],
          "outs": ["out/b.txt"]},
    "c": {"cmd": "mkdir -p out/c && cat out/b.txt > out/c/c.txt", "deps": ["out/b.txt"], "outs": ["out/c"]},
    "k": {"cmd": "mkdir -p out && if [ ! -e killed-once ]; then touch killed-once; kill -9 $$; fi; echo k > out/k.txt",
          "outs": ["out/k.txt"]},
    "x": {"cmd": "exit 3", "outs": ["out/x.txt"]},
    "y": {"cmd": "cat out/x.txt > out/y.txt", "deps": ["out/x.txt"], "outs": ["out/y.txt"]},
    "z": {"cmd": "mkdir -p out && echo z > out/z.txt", "outs": ["out/z.txt"]},
}


def _cli(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    return subprocess.run(["socialnav", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def test_the_runner_follows_dvc_and_stops_only_what_depends_on_a_failure(tmp_path):
    root = tmp_path / "shell"
    root.mkdir()
    _run(["git", "init", "-q"], root)
    _run(["dvc", "init", "-q"], root)
    _run(["dvc", "config", "core.analytics", "false"], root)
    (root / "dvc.yaml").write_text(yaml.safe_dump({"stages": SHELL_STAGES}))
    (root / "params.yaml").write_text("{}\n")
    (root / "out" / "c").mkdir(parents=True)
    (root / "out" / "c" / "stale.txt").write_text("from an earlier run")   # DVC removes an output before its stage
    result = _cli(["repro", "--workers", "2"], root)
    assert result.returncode == 2, result.stdout + result.stderr
    error = [ln for ln in result.stderr.splitlines() if ln.startswith("error:")]
    assert len(error) == 1 and "['x']" in error[0] and "['y']" in error[0], result.stderr
    assert "k: exit code -9; retrying" in result.stdout and "k: done in" in result.stdout
    lock = yaml.safe_load((root / "dvc.lock").read_text())["stages"]
    assert set(lock) == {"a", "b", "c", "k", "z"}                             # b saw a in dvc.lock: it passed
    assert sorted(p.name for p in (root / "out" / "c").iterdir()) == ["c.txt"]
    # Mended, only the failed stage and its dependant run; then nothing is stale.
    SHELL_STAGES["x"]["cmd"] = "mkdir -p out && echo x > out/x.txt"
    (root / "dvc.yaml").write_text(yaml.safe_dump({"stages": SHELL_STAGES}))
    result = _cli(["repro"], root)
    assert result.returncode == 0, result.stderr
    assert "2 of 7 stage(s) stale" in result.stdout
    assert {ln.split(":")[0] for ln in result.stdout.splitlines() if "done in" in ln} == {"x", "y"}
    assert "0 of 7 stage(s) stale" in _cli(["repro"], root).stdout
    assert "Data and pipelines are up to date" in _run(["dvc", "status"], root)
    # Every stage that finished, over both runs, is in times.tsv (k once: its killed try recorded nothing).
    rows = (root / ".socialnav-repro" / "times.tsv").read_text().splitlines()
    assert rows[0] == "stage\tseconds\tfinished_utc" and [r.split("\t")[0] for r in rows[1:]].count("k") == 1
    assert sorted(r.split("\t")[0] for r in rows[1:]) == ["a", "b", "c", "k", "x", "y", "z"]
    shown = _cli(["repro", "--times"], root)
    assert shown.returncode == 0 and "| all | 7 |" in shown.stdout, shown.stdout + shown.stderr


def test_the_stage_times_table_groups_by_stage_and_first_axis(tmp_path):
    times = {"parse": 4.0, "train@irl_risk-0": 100.0, "train@irl_risk-1": 120.4, "train@rl_risk-0": 50.0,
             "bench_train@zara2-irl_risk-0": 200.0, "bench_train@eth-irl_risk-0": 300.0}
    assert repro.times_table(times).splitlines() == [
        "| stages | count | total s | longest s |", "|---|---|---|---|",
        "| `bench_train` | 2 | 500 | 300 |",
        "| &nbsp;&nbsp;`bench_train@eth` | 1 | 300 | 300 |",
        "| &nbsp;&nbsp;`bench_train@zara2` | 1 | 200 | 200 |",
        "| `parse` | 1 | 4 | 4 |",
        "| `train` | 3 | 270 | 120 |",
        "| &nbsp;&nbsp;`train@irl_risk` | 2 | 220 | 120 |",
        "| &nbsp;&nbsp;`train@rl_risk` | 1 | 50 | 50 |",
        "| all | 6 | 774 | 300 |"]
    path = tmp_path / "times.tsv"
    path.write_text("stage\tseconds\tfinished_utc\nparse\t4.0\tT\nparse\t6.5\tT\n")
    assert repro.read_times(path) == {"parse": 6.5}            # a stage run again keeps its last time
    path.write_text("stage\tseconds\tfinished_utc\nparse\tfour\tT\n")
    with pytest.raises(InputError, match=r"times.tsv:2: expected 'stage<TAB>seconds<TAB>finished_utc'"):
        repro.read_times(path)


def test_a_target_brings_only_its_own_upstream(tmp_path):
    root = tmp_path / "shell"
    root.mkdir()
    _run(["git", "init", "-q"], root)
    _run(["dvc", "init", "-q"], root)
    stages = {k: v for k, v in SHELL_STAGES.items() if k in "abcz"}
    (root / "dvc.yaml").write_text(yaml.safe_dump({"stages": stages}))
    (root / "params.yaml").write_text("{}\n")
    result = _cli(["repro", "b"], root)
    assert result.returncode == 0, result.stderr
    assert set(yaml.safe_load((root / "dvc.lock").read_text())["stages"]) == {"a", "b"}
    bad = _cli(["repro", "nosuchstage"], root)
    assert bad.returncode == 2 and "no stage of dvc.yaml matches ['nosuchstage']" in bad.stderr


@pytest.fixture(scope="module")
def matrix_repo(tiny_repo):  # noqa: F811 - the fixture imported above
    raw = _tiny_params()
    raw["train"].update(TRAIN)
    raw["irl"].update({"iterations": 3})
    raw["eval"]["compare_crowds"] = []     # the runner is under test here, not the comparisons (test_dvc_e2e has them)
    (tiny_repo / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    _run(["git", "-c", "user.email=t@t", "-c", "user.name=t", "commit", "-qam", "matrix"], tiny_repo)
    return tiny_repo


def _same_run(a: Path, b: Path) -> None:
    """Byte-identical run folders: every checkpoint, history.tsv and run.json (no timings in any of them)."""
    same_run_bytes(a, b, files=("history.tsv", "run.json"))


@pytest.mark.slow
def test_repro_runs_the_whole_pipeline_in_parallel_and_dvc_records_it(matrix_repo):
    root = matrix_repo
    out = _run(["socialnav", "repro", "--workers", "2"], root)
    stages = set(yaml.safe_load((root / "dvc.lock").read_text())["stages"])
    for stage in ("validate", "features@risk", "train@irl_risk-0", "train@rl_risk-1", "select@irl_risk",
                  "evaluate_learned@rl_risk-students001", "evaluate_baseline@ground_truth-students001", "report"):
        assert f"{stage}: done in" in out and stage in stages
    assert "0 of" in _run(["socialnav", "repro"], root)
    assert not _ran(_run(["dvc", "repro"], root))          # plain DVC agrees: nothing to do
    # Determinism across executors: the same run as `socialnav train` alone, sequentially.
    cmd = ["socialnav", "train", "--method", "irl_risk", "--seed", "1", "--scenes", "data/scenes",
           "--features", "data/features", "--out", str(root / "sequential")]
    _run(cmd, root)
    _same_run(root / "data/models/irl_risk/seeds/seed_1", root / "sequential")


@pytest.mark.slow
def test_models_pushed_to_the_default_remote_come_back_and_nothing_reruns(matrix_repo):
    # Right after the parallel run (pytest keeps the file's order), the repository is complete and this `dvc repro`
    # runs nothing; run alone, it builds the pipeline first.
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


def _stage_pids(stage: str) -> list[int]:
    """The processes running dvc.yaml's ``stage``: stage commands spell no name (their placeholders are filled in
    from $DVC_STAGE), so they are found by that variable."""
    ps = subprocess.run(["pgrep", "-f", "socialnav train"], capture_output=True, text=True)
    pids = []
    for p in ps.stdout.split():
        try:
            environ = Path(f"/proc/{p}/environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if f"DVC_STAGE={stage}".encode() in environ and int(p) != os.getpid():
            pids.append(int(p))
    return pids


@pytest.mark.slow
def test_a_killed_worker_is_retried_and_ends_as_an_uninterrupted_run(matrix_repo):
    root = matrix_repo
    raw = yaml.safe_load((root / "params.yaml").read_text())
    raw["irl"]["iterations"] = 6                      # stale again: every run extends from its checkpoint
    (root / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    proc = subprocess.Popen(["socialnav", "repro", "train", "--workers", "2"], cwd=root, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    target = root / "data/models/irl_risk/seeds/seed_0/checkpoints/iter_4.pt"
    try:
        deadline = time.time() + 300
        while not target.exists() and time.time() < deadline and proc.poll() is None:
            time.sleep(0.2)
        assert target.exists(), "the run never reached iteration 4"
        pids = _stage_pids("train@irl_risk-0")
        assert pids, "no worker process to kill"
        for pid in pids:
            os.kill(pid, signal.SIGKILL)
        out, _ = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:       # a failed check: leave no repro holding the repository's DVC lock
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 0, out
    assert "train@irl_risk-0: exit code" in out and "retrying" in out and "train@irl_risk-0: done in" in out
    _run(["socialnav", "train", "--method", "irl_risk", "--seed", "0", "--scenes", "data/scenes", "--features",
          "data/features", "--out", str(root / "uninterrupted")], root)
    _same_run(root / "data/models/irl_risk/seeds/seed_0", root / "uninterrupted")


def _shell_repo(tmp_path: Path, stages: dict) -> Path:
    root = tmp_path / "shell"
    root.mkdir()
    _run(["git", "init", "-q"], root)
    _run(["dvc", "init", "-q"], root)
    _run(["dvc", "config", "core.analytics", "false"], root)
    (root / "dvc.yaml").write_text(yaml.safe_dump({"stages": stages}))
    (root / "params.yaml").write_text("{}\n")
    return root


def _group_alive(pgid: int) -> bool:
    """Whether any process of group ``pgid`` is still running (zombies, dead but not reaped, do not count)."""
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":      # fields after the name: state, ppid, pgrp, ...
            return True
    return False


def _wait_for(predicate, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.1)
    return predicate()


def test_a_second_repro_is_one_line_and_a_killed_one_leaves_no_stage_running(tmp_path):
    # The stage writes its shell's pid (its process group: socialnav repro starts each in one of its own), then
    # waits in a child process of that shell.
    root = _shell_repo(tmp_path, {"s": {"cmd": "echo $$ > s.pid && sleep 120 && mkdir -p out && touch out/s",
                                        "outs": ["out/s"]}})
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    first = subprocess.Popen(["socialnav", "repro"], cwd=root, env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    try:
        assert _wait_for(lambda: (root / "s.pid").is_file() and (root / "s.pid").read_text().strip(), 60)
        pgid = int((root / "s.pid").read_text())
        assert _group_alive(pgid) and pgid != first.pid
        second = _cli(["repro"], root)
        assert second.returncode == 2 and "Traceback" not in second.stderr, second.stderr
        assert second.stderr.strip().splitlines() == [
            f"error: another `socialnav repro` holds dvc.lock (pid {first.pid}; {root / '.socialnav-repro/lock'}): "
            "wait for it to end or stop it"], second.stderr
        first.send_signal(signal.SIGKILL)
        first.wait(timeout=10)
        assert _wait_for(lambda: not _group_alive(pgid), 20), "the stage's processes outlived socialnav repro"
    finally:
        if first.poll() is None:
            first.kill()
    assert not (root / "out" / "s").exists()


def test_a_command_not_found_is_said_so_and_not_retried(tmp_path):
    root = _shell_repo(tmp_path, {"n": {"cmd": "no_such_command_of_socialnav", "outs": ["out/n.txt"]},
                                  "z": SHELL_STAGES["z"]})
    result = _cli(["repro"], root)
    assert result.returncode == 2, result.stdout + result.stderr
    assert "n: exit code 127, command not found: is the venv on PATH?" in result.stdout, result.stdout
    assert "retrying" not in result.stdout and "z: done in" in result.stdout


def test_an_empty_rwlock_left_by_a_killed_dvc_is_removed_and_a_full_one_kept(tmp_path, capsys):
    tmp = tmp_path / ".dvc" / "tmp"
    tmp.mkdir(parents=True)
    assert not repro.clear_empty_rwlock(tmp_path)                  # none: nothing to do
    (tmp / "rwlock").write_text("")
    assert repro.clear_empty_rwlock(tmp_path) and not (tmp / "rwlock").exists()
    assert "removed an empty" in capsys.readouterr().out
    (tmp / "rwlock").write_text('{"read": {}, "write": {}}')       # DVC's own state: never touched
    assert not repro.clear_empty_rwlock(tmp_path) and (tmp / "rwlock").read_text().startswith("{")


def test_a_long_list_of_blocked_stages_is_cut_to_a_few_and_a_count():
    assert repro.some(["a", "b"]) == "['a', 'b']"
    assert repro.some([f"s{i}" for i in range(355)], shown=3) == "['s0', 's1', 's2'] and 352 more"
