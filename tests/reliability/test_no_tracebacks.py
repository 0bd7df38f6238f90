"""No tracebacks (issue 23, item 7).

- `socialnav view --screenshot` on a machine without a Vulkan driver ends in one ``error:`` line that says
  what to install; so does a viewer that fails for want of a render context;
- SIGINT (Ctrl-C: the terminal sends it to the whole process group) ends a command with exit code 130 and
  one ``error:`` line, no traceback and no KeyboardInterrupt from the process pool's workers, and nothing
  half-written left behind.
"""

from __future__ import annotations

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
from socialnav.artifacts import RunFolder, ScenesFolder
from tests.support import error_line, write_recorded_run, write_stage_inputs

ROOT = Path(__file__).resolve().parents[2]
HINT = "apt-get install mesa-vulkan-drivers"
runner = CliRunner()


def _cli(*args, env=None):
    return runner.invoke(app, [str(a) for a in args], env={"NO_COLOR": "1", **(env or {})})


@pytest.fixture(scope="module")
def recordings(tmp_path_factory) -> Path:
    """rec/ of a tiny dataset: social_force's episode files and the scene layer; params.yaml beside it."""
    return write_recorded_run(tmp_path_factory.mktemp("recorded"))


def _view(root: Path, *extra, env=None):
    return _cli("view", "--dataset", "tiny", "--ped", "1", "--recordings", root / "rec", "--params",
                root / "params.yaml", *extra, env=env)


def _vulkan_driver() -> bool:
    from socialnav.viz import view

    if hasattr(view, "vulkan_driver"):
        return view.vulkan_driver()
    return any(any(Path(d).glob("*.json")) for d in ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d"))


@pytest.mark.skipif(_vulkan_driver(), reason="this machine has a Vulkan driver: the real screenshot works")
def test_a_screenshot_without_a_vulkan_driver_is_one_line_with_the_install_hint(recordings, tmp_path):
    out = tmp_path / "shot.png"
    t0 = time.perf_counter()
    line = error_line(_view(recordings, "--screenshot", out))
    assert line.startswith(f"error: {out}: cannot take a headless screenshot: no Vulkan driver") and HINT in line
    assert time.perf_counter() - t0 < 60 and not out.exists()


def test_a_viewer_without_a_render_context_is_one_line_too(recordings, tmp_path, monkeypatch):
    import socialnav.viz.view as view

    fake = tmp_path / "rerun"
    fake.write_text("#!/bin/sh\necho '\x1b[33m WARN\x1b[0m wgpu: no adapter' >&2\n"
                    "echo 'ERROR Failed to get render context' >&2\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setattr(view, "rerun_executable", lambda: str(fake))
    monkeypatch.setattr(view, "vulkan_driver", lambda: True)
    out = tmp_path / "shot.png"
    line = error_line(_view(recordings, "--screenshot", out))
    assert line.startswith(f"error: {out}: headless screenshot failed: ") and HINT in line, line
    assert "(viewer: ERROR Failed to get render context)" in line, line


# ----------------------------------------------------------------------------- SIGINT
def _children(pid: int) -> list[int]:
    try:
        return [int(p) for p in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _start(args: list) -> subprocess.Popen:
    code = "import sys; from pipeline.cli import app; sys.argv[0] = 'socialnav'; app()"
    return subprocess.Popen([sys.executable, "-c", code, *map(str, args)], cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def _interrupt(proc: subprocess.Popen, ready, timeout: float = 180, sig: int = signal.SIGINT) -> tuple[int, str]:
    """Wait for ``ready()``, then send ``sig`` to the whole process group (SIGINT: as Ctrl-C does; SIGTERM: as `kill`
    or a job scheduler does); its exit code and stderr."""
    end = time.monotonic() + timeout
    try:
        while not ready():
            assert proc.poll() is None, "the command ended before it could be interrupted: " + proc.stderr.read()
            assert time.monotonic() < end, "the command never got there"
            time.sleep(0.05)
        os.killpg(proc.pid, sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode, err


def _one_interrupted_line(code: int, err: str, sig: int = signal.SIGINT) -> None:
    assert code == 128 + sig, (code, err[-3000:])                  # 130 for SIGINT, 143 for SIGTERM, as a shell's
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert lines == [f"error: interrupted ({signal.Signals(sig).name}); nothing half-written was kept (run the "
                     "command again to finish)"], err[-3000:]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-3000:]


def test_sigint_during_an_evaluation_with_its_recordings_writer(tmp_path, real_scene_factory):
    ScenesFolder(tmp_path / "scenes").save(real_scene_factory("students001"))
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({"eval": {
        "datasets": {"students001": ["students001"]}, "bootstrap": 20, "drift_segments": [10, 25, 50, 100, 200],
        "max_peds": 150}}))
    rec = tmp_path / "rec" / "orca" / "students001"
    proc = _start(["evaluate", "--method", "orca", "--dataset", "students001", "--scenes", tmp_path / "scenes",
                   "--out", tmp_path / "eval", "--recordings", rec, "--params", tmp_path / "params.yaml"])
    code, err = _interrupt(proc, lambda: bool(_children(proc.pid)) and bool(list(rec.parent.glob(".*.tmp"))))
    _one_interrupted_line(code, err)
    assert not (tmp_path / "eval" / "episodes.parquet").exists() and not rec.exists()
    assert not list(tmp_path.rglob(".*.tmp"))                      # the writer's folder removed on the way out


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_sigint_or_sigterm_during_training(tmp_path, mirror, sig):
    from socialnav.config import Params
    from socialnav.data.vsp import load_vsp_scene

    raw = {"train": {"max_peds": 6, "seeds": [0], "methods": ["irl_risk"]},
           "irl": {"iterations": 200, "rl_updates_per_iter": 2, "reward_hidden": 32},
           "rl": {"hidden": 32, "n_steps": 4}}
    params = Params.model_validate(raw)
    write_stage_inputs(tmp_path, load_vsp_scene(mirror / "students003.vsp", "students003", params.data).scene,
                       params, 6)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(raw))
    run = RunFolder(tmp_path / "run")
    proc = _start(["train", "--method", "irl_risk", "--seed", "0", "--scenes", tmp_path / "scenes", "--features",
                   tmp_path / "features", "--out", run.path, "--params", tmp_path / "params.yaml"])
    code, err = _interrupt(proc, lambda: run.checkpoint(1).exists(), sig=sig)
    _one_interrupted_line(code, err, sig)
    found = list(run.checkpoints())
    assert found == list(range(len(found))) and not list(tmp_path.rglob(".*.tmp"))
    assert not run.summary_path.exists()                          # an interrupted run is not a finished one
