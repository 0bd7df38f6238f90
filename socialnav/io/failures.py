"""Output folders and write failures: a full disk or a read-only folder is one line naming the artifact."""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

from socialnav.io.temps import _TEMP, remove_stale_temps, temp_prefix


def _raise_if_write_failure(e: OSError, artifact: Path) -> None:
    """Re-raise ``e`` as OutputError naming ``artifact`` when it is a failed write of it (not a failed read)."""
    from socialnav.errors import OutputError

    if e.errno is None:
        return          # not the file system's (a URLError while downloading, say)
    named = artifact_of_temp(e.filename) if e.filename else None
    if e.filename and named is None and Path(e.filename) != artifact:
        return          # about another file (an input the block read): not this write's failure
    raise OutputError(f"{named or artifact}: {os_reason(e)}") from e


def os_reason(e: OSError) -> str:
    """The system's words for an OSError's number ("No space left on device"), else its own message."""
    if e.errno is not None and e.errno in errno.errorcode:
        return os.strerror(e.errno)      # pyarrow, for one, wraps ENOSPC in a longer message of its own
    return e.strerror or str(e) or type(e).__name__


# ----------------------------------------------------------------------------- output folders and write failures
def ensure_writable_dir(path: str | Path, what: str) -> Path:
    """Create the folder ``path`` if needed and check a file can be created in it (then removed).

    Stages call it before their long work, so a mistyped ``--out`` (a file), a read-only disk or a
    folder without write permission fails at once, naming the folder, instead of after the work.
    ``what`` says what the folder is for (``"the expert features"``). Raises InputError.
    """
    from socialnav.errors import InputError

    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"{path}: exists and is not a folder; expected a folder for {what} (remove it or pick "
                         "another --out)")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=temp_prefix("write-check"), suffix=".tmp", dir=path)
        os.close(fd)
        os.unlink(probe)
        remove_stale_temps(path)     # what dead writers left here (a stage's outputs go here: it starts clean)
    except OSError as e:
        # Name the ancestor in the way where one is (mkdir failed there), else the folder, never the probe.
        blocked = Path(e.filename) if e.filename else path
        where = blocked if blocked in path.parents else path
        raise InputError(f"{where}: cannot write {what} here: {e.strerror or e}; expected a writable "
                         "folder") from None
    return path


def artifact_of_temp(path: str | Path) -> Path | None:
    """The artifact that an :func:`atomic_path` / :func:`atomic_dir` temporary ``path`` stands for; None if it is no
    such temporary.

    Temporaries are ``<parent>/.<name>.<pid>.<random>.tmp`` (``tempfile`` with the prefix and suffix those
    functions give), for a file or a folder; a path inside a temporary folder maps into the real one.
    """
    parts = list(Path(path).parts)
    found = False
    for i, part in enumerate(parts):
        m = _TEMP.fullmatch(part)
        if m is not None:
            parts[i] = m["name"]
            found = True
    return Path(*parts) if found else None


def describe_write_failure(exc: OSError, fallback: str | Path | None = None) -> str:
    """``"<file>: <reason>"`` for an OSError that escaped the atomic writers (a folder that cannot be made, say).

    ``<file>`` is the error's own file name (the artifact where that is an atomic temporary), else
    ``fallback`` (the stage's output folder).
    """
    name = (artifact_of_temp(exc.filename) or exc.filename) if exc.filename else None
    if isinstance(exc, (FileExistsError, NotADirectoryError)) and name:
        # mkdir met a file where the output's path needs a folder: the system says only "File exists" or
        # "Not a directory", naming the file or the folder below it
        blocker = next((p for p in (Path(name), *Path(name).parents) if p.is_file()), None)
        if blocker is not None:
            return f"{fallback or name}: cannot be written: {blocker} is a file, and the path needs a folder there"
    return f"{name or fallback or 'output'}: {os_reason(exc)}"
