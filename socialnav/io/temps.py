"""Temporaries of dead processes: named with their writer's process id, removed by the next writer."""

from __future__ import annotations

import os
import re
import shutil
import tempfile
import time
from pathlib import Path

# ----------------------------------------------------------------------------- temporaries of dead processes
LEGACY_TEMP_AGE_S = 24 * 3600      # temporaries named before the PID was in the name: stale after a day
# .<name>.<pid>.<random>.tmp (atomic_path, atomic_dir, Staged, the write check); .report-new.<pid>.<random> and
# .report-old.<pid>.<random> (the report's staging folders).
_TEMP = re.compile(r"\.(?P<name>.+)\.(?P<pid>[0-9]+)\.[A-Za-z0-9_]+\.tmp")
_REPORT_TEMP = re.compile(r"\.report-(?:new|old)\.(?P<pid>[0-9]+)\.[A-Za-z0-9_]+")
_LEGACY_TEMP = re.compile(r"\.(?P<name>.+)\.[a-z0-9_]{8}\.tmp|\.report-(?:new|old)\.[a-z0-9_]{8}")


def new_temp(path: Path) -> Path:
    """An empty temporary file beside ``path`` (its folder created, dead writers' temporaries of ``path``
    removed first), named so that :func:`artifact_of_temp` and :func:`remove_stale_temps` know it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(path.parent, path.name)
    fd, tmp = tempfile.mkstemp(prefix=temp_prefix(path.name), suffix=".tmp", dir=path.parent)
    os.close(fd)
    return Path(tmp)


def temp_prefix(name: str) -> str:
    """The prefix of this process's temporaries for ``name`` (``.<name>.<pid>.``)."""
    return f".{name}.{os.getpid()}."


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True             # someone else's process (or not a pid we can ask about): leave it
    return True


def remove_stale_temps(folder: str | Path, name: str | None = None) -> list[Path]:
    """Remove the temporaries in ``folder`` (of artifact ``name`` only, when given) that no running process owns.

    One is stale when the process whose id is in its name is gone, or (a name from before the id was in
    it) when it is older than :data:`LEGACY_TEMP_AGE_S`. A running writer's temporaries, this process's
    included, are never removed. Returns what was removed; errors removing one are ignored (the next
    writer tries again).
    """
    folder = Path(folder)
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return []
    removed = []
    for entry in entries:
        if not entry.name.startswith("."):
            continue
        m = _TEMP.fullmatch(entry.name) or _REPORT_TEMP.fullmatch(entry.name)
        if m is not None:
            if name is not None and m.groupdict().get("name") != name:
                continue
            if _alive(int(m["pid"])):
                continue
        else:
            legacy = _LEGACY_TEMP.fullmatch(entry.name)
            if legacy is None or (name is not None and legacy["name"] != name):
                continue
            try:
                if time.time() - entry.stat(follow_symlinks=False).st_mtime < LEGACY_TEMP_AGE_S:
                    continue
            except OSError:
                continue
        path = Path(entry.path)
        try:
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(path)
            else:
                path.unlink()
            removed.append(path)
        except OSError:
            pass
    return removed
