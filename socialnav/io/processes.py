"""Worker processes and Ctrl-C: a stage's workers ignore SIGINT and end with their parent."""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator
from contextlib import contextmanager


# ----------------------------------------------------------------------------- worker processes and Ctrl-C
@contextmanager
def sigint_blocked() -> Iterator[None]:
    """SIGINT held back in this thread while the block runs (delivered when it ends): wrap what forks worker
    processes, so each starts with it blocked and has ignored it (:func:`ignore_sigint`) before any arrives.

    A terminal's Ctrl-C reaches the whole process group; a worker that got it while starting up would print a
    traceback. The parent handles it (the CLI's one line) and stops its workers itself.
    """
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def ignore_sigint() -> None:
    """In a worker process: ignore SIGINT from now on (then unblock it, see :func:`sigint_blocked`), and let SIGTERM
    end it at once, as by default (the CLI's SIGTERM handler, inherited by the fork, is the parent's)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


PR_SET_PDEATHSIG = 1        # linux/prctl.h


def end_with_parent(sig: int = signal.SIGKILL, parent: int | None = None) -> bool:
    """In a worker process: the kernel sends ``sig`` to this process when its parent ends, even by SIGKILL
    (Linux ``prctl(PR_SET_PDEATHSIG)``), so no worker outlives the command that started it. ``parent``: the
    parent's pid (default: multiprocessing's parent, else ``os.getppid()``); when it is already gone, this
    process ends at once. Returns whether the kernel took the request (False elsewhere than Linux).

    The signal comes when the parent *thread* that forked this process ends: fork workers from a thread that
    lives as long as they do (the main thread; a process pool with the fork context forks on its first submit).
    """
    import ctypes
    import multiprocessing
    import sys

    if not sys.platform.startswith("linux"):
        return False
    if parent is None:
        mp_parent = multiprocessing.parent_process()
        parent = mp_parent.pid if mp_parent is not None else os.getppid()
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    if os.getppid() != parent:      # the parent died before the request: nobody is left to send the signal
        os.kill(os.getpid(), sig)
    return True
