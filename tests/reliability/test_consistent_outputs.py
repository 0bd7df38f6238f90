"""Consistent outputs under failure (issue 23, item 3).

- evaluate publishes its recordings, episodes.parquet and metrics.json together or not at all: a full
  disk for the recordings (or for --out) leaves every previous output as it was, and the error names
  the file that failed, not another one;
- temporaries of dead processes (``.<name>.<pid>.<random>.tmp``, the report's ``.report-new.*``) are
  removed when the next writer starts, those of running processes never; DVC ignores them meanwhile;
- a SIGKILLed evaluate leaves a temporary recordings folder that the next evaluate removes;
- ``report --out`` that is a file fails at once, before any input is read.
"""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from pipeline.cli import app
from socialnav.artifacts import ScenesFolder
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.io import sha256_file
from tests.support import error_line

ROOT = Path(__file__).resolve().parents[2]
runner = CliRunner()
SCENE = "students003"


def _cli(*args):
    return runner.invoke(app, [str(a) for a in args], env={"NO_COLOR": "1"})


@pytest.fixture
def tree(tmp_path) -> Path:
    tracks = [straight_track((0, 0), (1, 0), 60), straight_track((4, 0.1), (-1, 0), 60),
              straight_track((0, 2), (0.9, 0.0), 50), straight_track((5, 3), (-0.8, -0.2), 50)]
    ScenesFolder(tmp_path / "scenes").save(scene_from_tracks(tracks, starts=[0, 0, 5, 8], name=SCENE))
    _params(tmp_path, personal=1.2)
    return tmp_path


def _params(root: Path, personal: float) -> Path:
    path = root / "params.yaml"
    path.write_text(yaml.safe_dump({"eval": {"datasets": {"tiny": [SCENE]}, "bootstrap": 20, "drift_segments": [10],
                                             "personal": personal}}))
    return path


def _evaluate(root: Path):
    return _cli("evaluate", "--method", "social_force", "--dataset", "tiny", "--scenes", root / "scenes",
                "--out", root / "eval", "--recordings", root / "rec" / "social_force" / "tiny",
                "--params", root / "params.yaml")


def _outputs(root: Path) -> dict[str, str]:
    files = [root / "eval" / "episodes.parquet", root / "eval" / "metrics.json",
             *sorted((root / "rec" / "social_force" / "tiny").iterdir())]
    return {str(p.relative_to(root)): sha256_file(p) for p in files}


def _temps(root: Path) -> list[str]:
    return sorted(str(p) for p in root.rglob(".*.tmp"))


@pytest.fixture
def evaluated(tree) -> dict[str, str]:
    """A first evaluation, then params under which a second one would write other numbers."""
    assert _evaluate(tree).exit_code == 0
    before = _outputs(tree)
    _params(tree, personal=2.5)
    return before


def test_a_full_recordings_disk_publishes_nothing_and_names_the_recording(tree, evaluated, monkeypatch):
    from socialnav.viz import episode

    real = episode.EpisodeWriter.write

    def full(self, path, *args, **kwargs):
        if "ped3" in Path(path).name:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(self, path, *args, **kwargs)

    monkeypatch.setattr(episode.EpisodeWriter, "write", full)
    line = error_line(_evaluate(tree))
    target = tree / "rec" / "social_force" / "tiny" / f"social_force__tiny__seed0__{SCENE}__ped3.rrd"
    assert line == f"error: {target}: No space left on device", line
    assert _outputs(tree) == evaluated and _temps(tree) == []       # episodes and metrics too: as they were


@pytest.mark.parametrize("failing", ["metrics.json", "episodes.parquet"])
def test_a_full_out_disk_names_the_file_that_failed(tree, evaluated, monkeypatch, failing):
    def full(path, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    if failing == "metrics.json":
        real = Path.write_text
        monkeypatch.setattr(Path, "write_text", lambda self, *a, **k: full(self) if self.name.startswith(
            ".metrics.json.") else real(self, *a, **k))
    else:   # the table is serialised in memory (its sha256 goes into metrics.json), then written
        real = Path.write_bytes
        monkeypatch.setattr(Path, "write_bytes", lambda self, *a, **k: full(self) if self.name.startswith(
            ".episodes.parquet.") else real(self, *a, **k))
    line = error_line(_evaluate(tree))
    assert line == f"error: {tree / 'eval' / failing}: No space left on device", line
    assert _outputs(tree) == evaluated and _temps(tree) == []


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_temporaries_of_dead_processes_are_removed_at_start_and_live_ones_kept(tree, evaluated):
    dead, live = _dead_pid(), os.getpid()
    rec_parent = tree / "rec" / "social_force"
    stale = [rec_parent / f".tiny.{dead}.abcd1234.tmp", tree / "eval" / f".episodes.parquet.{dead}.x1y2z3w4.tmp",
             tree / "eval" / f".write-check.{dead}.q1w2e3r4.tmp"]
    keep = [rec_parent / f".tiny.{live}.abcd1234.tmp", tree / "eval" / ".metrics.json.k2j3h4g5.tmp"]   # a live
    for p in stale[:1] + keep[:1]:                                        # writer's; one from before, recent
        p.mkdir()
        (p / "x.rrd").write_bytes(b"half")
    for p in stale[1:] + keep[1:]:
        p.write_bytes(b"half")
    assert _evaluate(tree).exit_code == 0
    assert not any(p.exists() for p in stale) and all(p.exists() for p in keep)
    reports = tree / "reports"
    reports.mkdir()
    (reports / f".report-new.{dead}.abcd1234").mkdir()
    (reports / f".report-old.{dead}.abcd1234").mkdir()
    (reports / f".report-new.{live}.abcd1234").mkdir()
    _cli("report", "--eval", tree / "nowhere", "--out", reports, "--params", tree / "params.yaml")
    assert sorted(p.name for p in reports.iterdir()) == [f".report-new.{live}.abcd1234"]


def test_dvc_ignores_temporaries():
    ignored = (ROOT / ".dvcignore").read_text().split()
    assert {".*.tmp", ".report-new.*", ".report-old.*"} <= set(ignored)


def test_a_killed_evaluation_leaves_a_temporary_the_next_one_removes(tmp_path, real_scene_factory):
    ScenesFolder(tmp_path / "scenes").save(real_scene_factory("students001"))
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({"eval": {
        "datasets": {"students001": ["students001"]}, "bootstrap": 20, "drift_segments": [10, 25, 50, 100, 200],
        "max_peds": 150}}))
    rec = tmp_path / "rec" / "orca" / "students001"
    args = [str(a) for a in ("evaluate", "--method", "orca", "--dataset", "students001", "--scenes",
                             tmp_path / "scenes", "--out", tmp_path / "eval", "--recordings", rec, "--params",
                             tmp_path / "params.yaml")]
    code = "import sys; from pipeline.cli import app; sys.argv[0] = 'socialnav'; app()"
    proc = subprocess.Popen([sys.executable, "-c", code, *args], cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        end = time.monotonic() + 120
        while not list(rec.parent.glob(f".students001.{proc.pid}.*.tmp")) and time.monotonic() < end:
            assert proc.poll() is None, "the evaluation ended before it could be killed"
            time.sleep(0.05)
        left = list(rec.parent.glob(f".students001.{proc.pid}.*.tmp"))
        assert left, "no temporary recordings folder appeared"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert all(p.exists() for p in left)                                  # kill -9: nothing cleaned up
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({"eval": {
        "datasets": {"students001": ["students001"]}, "bootstrap": 20, "drift_segments": [10], "max_peds": 2}}))
    r = _cli(*args)
    assert r.exit_code == 0, r.output
    assert _temps(tmp_path) == [] and (rec / "index.parquet").is_file()


def test_report_out_that_is_a_file_fails_before_reading_anything(tmp_path):
    out = tmp_path / "reports"
    out.write_text("not a folder")
    line = error_line(_cli("report", "--eval", tmp_path / "nowhere", "--out", out))
    assert line.startswith(f"error: {out}: exists and is not a folder"), line
