"""No worker outlives the command that started it: a `kill -9` of the parent ends its pool workers (the kernel's
parent-death signal, socialnav.io.end_with_parent), for evaluate's recordings writer and ablate's workers.
(`socialnav repro`'s stage commands: tests/pipeline/test_repro.py.)"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# A parent that starts a pool the way each command does, prints its worker's pid, then waits to be killed.
PARENTS = {
    "recordings writer": """
        from socialnav.config import EnvConfig, FeaturesConfig
        from socialnav.viz.writer import RecordingsWriter
        w = RecordingsWriter(Path(sys.argv[1]) / "rec", {}, EnvConfig(), FeaturesConfig(), processes=1).__enter__()
        pid = w._pool.submit(os.getpid).result()
    """,
    "ablate worker": """
        from concurrent.futures import ProcessPoolExecutor
        from pipeline.tools.ablate import _start_worker
        pool = ProcessPoolExecutor(max_workers=1, initializer=_start_worker)
        pid = pool.submit(os.getpid).result()
    """,
}


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"                 # a zombie has ended (only not reaped yet)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the parent-death signal is Linux's")
@pytest.mark.parametrize("kind", sorted(PARENTS))
def test_a_killed_parent_leaves_no_worker(tmp_path, kind):
    code = "import os, sys, time\nfrom pathlib import Path\n" + textwrap.dedent(PARENTS[kind]) + \
        "print(pid, flush=True)\ntime.sleep(120)\n"
    env = {**os.environ, "PYTHONPATH": f"{REPO}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    parent = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], env=env, stdout=subprocess.PIPE, text=True)
    try:
        worker = int(parent.stdout.readline())
        assert worker != parent.pid and _running(worker)
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
        end = time.monotonic() + 10
        while _running(worker) and time.monotonic() < end:
            time.sleep(0.05)
        assert not _running(worker), f"{kind} {worker} outlived its parent"
    finally:
        parent.kill()
        parent.wait()


def test_a_worker_whose_parent_is_already_gone_ends_at_once():
    # The race end_with_parent closes: the parent died before the request was made.
    code = ("import os\nfrom socialnav.io import end_with_parent\n"
            "end_with_parent(parent=os.getppid() + 1 if os.getppid() != 1 else 2)\nprint('survived')\n")
    env = {**os.environ, "PYTHONPATH": f"{REPO}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=30)
    assert res.returncode == -signal.SIGKILL and "survived" not in res.stdout
