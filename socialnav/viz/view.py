"""Open recordings in the Rerun viewer: the layout file, the command line, a headless screenshot.

What rerun 0.41 does with several local files (measured): it registers every ``.rrd`` in its
viewer catalog, where files with the same application and recording id become layers of one
recording, so the scene layer and several episode files are one recording, everything on the
scene's frames. That recording is laid out by the default blueprint of the first file registered
(given first: 5 of 5 runs; given last, it was applied in 1 of 2), and a separate ``.rbl`` is not
applied to catalog recordings at all. So ``socialnav view`` writes a small layout file
(:func:`write_layout`: recording properties and the blueprint for these episodes), the only file
with a blueprint, and passes it first, then the scene layer, then the episode files.

The viewer serves on ``--bind 127.0.0.1`` only (the CLI's default is every interface), with Rerun's
usage analytics off (:func:`socialnav.viz.rrd.rerun_env`). A headless screenshot needs a Vulkan
driver: without one the command says so in one line, with what to install.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import tempfile
import time
from pathlib import Path

import rerun as rr

from socialnav.io import atomic_path
from socialnav.viz.layout import APPLICATION_ID, blueprint, scene_recording_id
from socialnav.viz.rrd import rerun_env, rerun_executable

BIND = "127.0.0.1"
SCREENSHOT_SIZE = (1600, 900)     # logical points
VULKAN_HINT = "a Vulkan driver is needed (a CPU one is enough; on Debian: apt-get install mesa-vulkan-drivers)"
# Where the Vulkan loader finds drivers (ICD manifests), and the variables that point it elsewhere.
VULKAN_ICD_DIRS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d")
VULKAN_ENV = ("VK_ICD_FILENAMES", "VK_DRIVER_FILES", "VK_ADD_DRIVER_FILES")


def vulkan_driver() -> bool:
    """Whether the Vulkan loader can find a driver: an ICD manifest in its folders or named by its variables."""
    if any(os.environ.get(v) for v in VULKAN_ENV):
        return True
    return any(Path(d).is_dir() and any(Path(d).glob("*.json")) for d in VULKAN_ICD_DIRS)


def write_layout(path: Path, scene: str, agents: list[tuple[str, int, int]], frames: tuple[int, int] | None,
                 bounds: tuple[float, float, float, float] | None, panels: list[str] | None) -> Path:
    """A small .rrd in the scene's recording whose default blueprint lays out these episodes
    (:func:`socialnav.viz.layout.blueprint`); the viewer must be given it first."""
    path = Path(path)
    with atomic_path(path) as tmp:
        rec = rr.RecordingStream(APPLICATION_ID, recording_id=scene_recording_id(scene), send_properties=True)
        try:
            rec.save(tmp, default_blueprint=blueprint(agents, frames, bounds, panels))
            rec.send_recording_name(scene)        # some data: the catalog registers no file without any
            rec.flush()
        finally:
            rec.disconnect()
    return path


def viewer_command(files: list[Path], rerun: str | None = None) -> list[str]:
    """``rerun --bind 127.0.0.1 FILE...`` (the layout file first, see the module docstring); run it with
    :func:`~socialnav.viz.rrd.rerun_env` (analytics off)."""
    return [rerun or rerun_executable(), "--bind", BIND, *[str(f) for f in files]]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind((BIND, 0))
        return int(s.getsockname()[1])


def _wait_for_port(port: int, proc: subprocess.Popen, timeout: float) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise RuntimeError(f"the headless viewer exited with code {proc.returncode}")
        try:
            socket.create_connection((BIND, port), timeout=0.2).close()
            return
        except OSError:
            time.sleep(0.1)
    raise TimeoutError(f"the headless viewer did not listen on {BIND}:{port} within {timeout:.0f} s")


def _stop(proc: subprocess.Popen) -> None:
    """End the viewer's process group: the wrapper and the viewer binary it started."""
    try:
        os.killpg(proc.pid, signal.SIGTERM)
    except ProcessLookupError:
        return
    end = time.monotonic() + 10.0
    while time.monotonic() < end:
        proc.poll()                      # reap the wrapper, so only live members keep the group
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def screenshot(files: list[Path], out: Path, frame: int, size: tuple[int, int] = SCREENSHOT_SIZE,
               rerun: str | None = None, timeout: float = 60.0) -> Path:
    """A PNG of the viewer showing ``files`` (as :func:`viewer_command` opens them) at ``frame``.

    Runs the native viewer headless on a free port of 127.0.0.1 and drives it with rerun's
    ``ViewerClient``: open, go to the recording, set the time, save. The viewer's own
    ``--screenshot-to`` fires before a catalog recording has streamed in. Needs a Vulkan
    driver (on Debian, ``mesa-vulkan-drivers``: a CPU rasterizer is enough).
    """
    from rerun.experimental import ViewerClient

    from socialnav.errors import ToolError

    if not vulkan_driver():
        raise ToolError(f"{out}: cannot take a headless screenshot: no Vulkan driver on this machine; {VULKAN_HINT}")
    out = Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    port = _free_port()
    cmd = [rerun or rerun_executable(), "--bind", BIND, "--port", str(port), "--headless",
           "--window-size", f"{size[0]}x{size[1]}", "--hide-welcome-screen"]
    log = tempfile.TemporaryFile("w+")
    # Its own process group: the `rerun` entry point is a Python wrapper that runs the viewer binary
    # as a child, and terminating the wrapper alone would leave the viewer running.
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=log, text=True, start_new_session=True,
                            env=rerun_env())
    try:
        _wait_for_port(port, proc, timeout)
        client = ViewerClient.connect(f"rerun+http://{BIND}:{port}/proxy")
        client.open([str(Path(f).resolve()) for f in files])
        end = time.monotonic() + timeout
        while True:
            state = client.get_state()
            if state.recordings and not state.loading:
                break
            if time.monotonic() > end:
                raise TimeoutError(f"the viewer did not load {[str(f) for f in files]} within {timeout:.0f} s")
            time.sleep(0.2)
        recording = state.recordings[0]
        client.set_location(recording.location)
        client.set_time("frame", sequence=int(frame), play_state="paused", recording=recording.store_id)
        time.sleep(1.0)     # let the chunks around the cursor arrive before painting
        client.save_screenshot(str(out))
    except Exception as e:
        log.seek(0)
        raise ToolError(f"{out}: headless screenshot failed: {_one_line(e)}{_viewer_said(log.read())}; "
                        f"{VULKAN_HINT}") from None
    finally:
        _stop(proc)
        log.close()
    if not out.is_file():
        raise ToolError(f"{out}: the headless viewer wrote no screenshot; {VULKAN_HINT}")
    return out


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split())[:300] or type(e).__name__


def _viewer_said(log: str) -> str:
    """The viewer's last error or warning line (its log has colour codes and timestamps), as ``" (viewer: ...)"``."""
    lines = [re.sub(r"\x1b\[[0-9;]*m", "", ln).strip() for ln in log.splitlines()]
    lines = [ln for ln in lines if ln]
    picked = [ln for ln in lines if re.search(r"ERROR|WARN|render context|[Vv]ulkan|adapter", ln)] or lines
    return f" (viewer: {' '.join(picked[-1].split())[:300]})" if picked else ""
