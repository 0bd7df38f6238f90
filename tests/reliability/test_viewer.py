"""The viewer (issue 23, item 8): `socialnav view` opens only valid recordings of its own folder, in a
temporary folder of its own, with Rerun's usage analytics off for every ``rerun`` process it starts.

The viewer itself is a fake ``rerun`` here (a script that records its arguments and environment):
no window opens. ``rerun rrd verify`` runs for real, under a home folder of the test's own, so what
analytics would write there can be seen.
"""

from __future__ import annotations

import os
import shlex
import stat
import tempfile
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from pipeline.cli import app
from socialnav.io import write_digest
from tests.support import error_line, write_recorded_run

runner = CliRunner()


def _cli(*args, env=None):
    return runner.invoke(app, [str(a) for a in args], env={"NO_COLOR": "1", **(env or {})})


@pytest.fixture
def recordings(tmp_path) -> Path:
    """rec/ of a tiny dataset: social_force's episode files and the scene layer; params.yaml beside it."""
    return write_recorded_run(tmp_path / "run")


@pytest.fixture
def home(tmp_path, monkeypatch) -> Path:
    """A home folder of the test's own (where Rerun keeps its analytics config and queued events)."""
    home = tmp_path / "home"
    home.mkdir()
    for var in ("XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME", "CI"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.setenv("FORCE_RERUN_ANALYTICS", "1")         # even so
    return home


@pytest.fixture
def fake_viewer(tmp_path, monkeypatch) -> Path:
    """A ``rerun`` that writes its arguments and environment to ``viewer.log`` and exits 0."""
    import socialnav.viz.view as view

    log = tmp_path / "viewer.log"
    fake = tmp_path / "fake-rerun"
    fake.write_text(f"#!/bin/sh\necho \"ARGS $*\" >> {log}\nenv >> {log}\nexit 0\n")
    fake.chmod(0o755)
    monkeypatch.setattr(view, "rerun_executable", lambda: str(fake))
    return log


def _view(root: Path, *extra):
    return _cli("view", "--dataset", "tiny", "--ped", "1", "--recordings", root / "rec", "--params",
                root / "params.yaml", *extra)


def _episode(root: Path) -> Path:
    return root / "rec" / "social_force" / "tiny" / "social_force__tiny__seed0__students003__ped1.rrd"


def _files(home: Path) -> list[str]:
    return sorted(str(p.relative_to(home)) for p in home.rglob("*") if p.is_file())


def test_a_damaged_recording_is_refused_before_the_viewer_opens(recordings, fake_viewer):
    bad = _episode(recordings)
    data = bytearray(bad.read_bytes())
    bad.write_bytes(bytes(data[: len(data) - 40]))               # its footer cut off
    line = error_line(_view(recordings))
    assert line.startswith(f"error: {bad}: not a valid Rerun recording ("), line
    assert not fake_viewer.exists()                              # the viewer never started


@pytest.mark.parametrize("name", ["/etc/hostname", "../../../../etc/hostname", "sub/dir.rrd", "x.txt", ".."])
def test_an_index_naming_a_file_outside_its_folder_is_refused(recordings, fake_viewer, name):
    index = recordings / "rec" / "social_force" / "tiny" / "index.parquet"
    rows = pd.read_parquet(index)
    rows.loc[rows["ped_id"] == 1, "file"] = name
    rows.to_parquet(index, index=False)
    write_digest(index)                                          # a bad writer, not damage: the digest agrees
    line = error_line(_view(recordings))
    assert line.startswith(f"error: {index}: row ") and "expected the name of an .rrd file" in line, line
    assert not fake_viewer.exists()


def test_each_run_has_a_temporary_folder_of_its_own_removed_when_the_viewer_ends(recordings, fake_viewer):
    assert _view(recordings).exit_code == 0
    assert _view(recordings).exit_code == 0
    runs = [ln.split()[1:] for ln in fake_viewer.read_text().splitlines() if ln.startswith("ARGS ")]
    layouts = [Path(args[2]) for args in runs]                 # --bind 127.0.0.1 <layout> <scene layer> <episodes>
    assert layouts[0].parent != layouts[1].parent and all(p.parent.name.startswith("socialnav-view-") for p in layouts)
    assert not any(p.parent.exists() for p in layouts)           # removed once the viewer ended
    assert all(p.parent != Path(tempfile.gettempdir()) / "socialnav-view" for p in layouts)   # no shared folder
    r = _view(recordings, "--print")
    layout = Path(shlex.split(r.output.strip().splitlines()[-1])[4])
    assert stat.S_IMODE(layout.parent.stat().st_mode) == 0o700   # not readable by other users
    assert layout.is_file()                                      # --print: kept for the command it printed


def test_print_keeps_one_layout_per_pedestrian_in_the_cache_not_a_folder_per_run(recordings, fake_viewer, tmp_path,
                                                                                   monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    before = set(Path(tempfile.gettempdir()).glob("socialnav-view-*"))
    layouts = {Path(shlex.split(_view(recordings, "--print").output.strip().splitlines()[-1])[4]) for _ in range(2)}
    (layout,) = layouts                                            # the same file both times
    assert layout.parent == tmp_path / "cache" / "socialnav" / "view" and layout.is_file()
    assert stat.S_IMODE(layout.parent.stat().st_mode) == 0o700
    assert set(Path(tempfile.gettempdir()).glob("socialnav-view-*")) == before


def test_a_sigterm_while_the_viewer_runs_still_removes_the_temporary_folder(recordings, fake_viewer, tmp_path):
    # The viewer sends this process SIGTERM (as `kill` or a closing session would) and waits to be stopped.
    fake = tmp_path / "fake-rerun"
    fake.write_text(f"#!/bin/sh\necho \"ARGS $*\" >> {fake_viewer}\nkill -TERM {os.getpid()}\nsleep 5\n")
    result = _view(recordings)
    assert result.exit_code == 128 + 15, result.output
    layout = Path(fake_viewer.read_text().split()[3])              # ARGS --bind 127.0.0.1 <layout> ...
    assert layout.parent.name.startswith("socialnav-view-") and not layout.parent.exists()


def test_rerun_analytics_are_off_for_every_rerun_process(recordings, fake_viewer, home):
    assert _view(recordings).exit_code == 0                     # runs `rerun rrd verify` (real) and the viewer
    assert _files(home) == [], _files(home)                     # no analytics config, no queued events
    env = dict(ln.split("=", 1) for ln in fake_viewer.read_text().splitlines() if "=" in ln and
               not ln.startswith("ARGS "))
    assert env.get("CI") == "1" and "FORCE_RERUN_ANALYTICS" not in env
    printed = _view(recordings, "--print").output.strip().splitlines()[-1]
    assert printed.startswith("CI=1 ") and " --bind 127.0.0.1 " in printed


def test_the_check_sees_what_rerun_writes_with_analytics_on(home, recordings):
    """Without the project's environment, the same `rerun rrd verify` writes under the home folder: the test above
    would see it."""
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "CI"}
    subprocess.run([str(Path(sys.executable).parent / "rerun"), "rrd", "verify", str(_episode(recordings))],
                   env=env, capture_output=True, timeout=60)
    assert any("rerun" in f for f in _files(home)), _files(home)
