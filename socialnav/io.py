"""Atomic writes: every artifact is written to a temporary path beside it, then renamed.

A temporary is ``<parent>/.<name>.<pid>.<random>.tmp`` (a file or a folder): the writer's process id is in
its name, so one left by a process that died (``kill -9``, a power cut) is known for what it is and
removed by the next writer (:func:`remove_stale_temps`), while a running writer's are never touched.
"""

from __future__ import annotations

import errno
import hashlib
import io
import json
import os
import re
import shutil
import signal
import tempfile
import time
import zipfile
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import overload


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it into place only if the block succeeds.

    A write that fails (an OSError with no file name, or naming the temporary: a full disk, a
    read-only file system) raises :class:`~socialnav.errors.OutputError` naming ``path``.
    """
    path = Path(path)
    tmp_path = new_temp(path)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o644)  # mkstemp creates 0600; artifacts are meant to be shared
        os.replace(tmp_path, path)
    except OSError as e:
        _raise_if_write_failure(e, path)
        raise
    finally:
        if tmp_path.is_symlink() or tmp_path.exists():
            tmp_path.unlink()


@contextmanager
def atomic_dir(path: str | Path) -> Iterator[Path]:
    """Yield a temporary folder next to ``path``; replace ``path`` with it only if the block succeeds.

    Failed writes inside it raise :class:`~socialnav.errors.OutputError` naming the file in ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(path.parent, path.name)
    tmp = Path(tempfile.mkdtemp(prefix=temp_prefix(path.name), suffix=".tmp", dir=path.parent))
    try:
        yield tmp
        os.chmod(tmp, 0o755)
        if path.exists():
            shutil.rmtree(path)
        os.replace(tmp, path)
    except OSError as e:
        _raise_if_write_failure(e, path)
        raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)


class Staged:
    """Files written now, beside their targets, and put in place later all together (:meth:`commit`: renames
    only) or not at all (:meth:`discard`, also what leaving a ``with`` block on an error does).

    A write that fails raises OutputError naming its own file (as :func:`atomic_path` does), so a stage
    that stages its outputs before it publishes another one (evaluate: the episodes and metrics, then
    the recordings) reports the file that actually failed and publishes none on a failure.
    """

    def __init__(self) -> None:
        self._items: list[tuple[Path, Path]] = []

    def write(self, path: str | Path, writer: Callable[[Path], object]) -> None:
        """Write ``path``'s content (``writer(tmp)``) to a temporary beside it."""
        path = Path(path)
        tmp_path = new_temp(path)
        try:
            writer(tmp_path)
            os.chmod(tmp_path, 0o644)
        except BaseException as e:
            tmp_path.unlink(missing_ok=True)
            if isinstance(e, OSError):
                _raise_if_write_failure(e, path)
            raise
        self._items.append((tmp_path, path))

    def commit(self) -> None:
        """Rename every staged file into place, in the order written."""
        while self._items:
            tmp, path = self._items[0]
            try:
                os.replace(tmp, path)
            except OSError as e:
                _raise_if_write_failure(e, path)
                raise
            self._items.pop(0)

    def discard(self) -> None:
        """Remove every staged file not yet in place."""
        for tmp, _ in self._items:
            tmp.unlink(missing_ok=True)
        self._items.clear()

    def __enter__(self) -> Staged:
        return self

    def __exit__(self, kind, value, tb) -> None:
        if kind is None:
            self.commit()
        self.discard()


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


def sha256_file(path: str | Path) -> str:
    """Hex sha256 of a file, read in 1 MiB chunks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


# ----------------------------------------------------------------------------- content digests written with a file
# A file some later command reads and that nothing else checks gets its sha256 written with it, and the reader
# checks it: a flipped bit or a hand edit is one error naming the file and what rebuilds it, never a wrong
# result. Three forms: a sidecar ``<name>.sha256`` beside a binary file (in the same DVC output folder), a
# ``content_sha256`` key inside a JSON object, and a ``row_sha256`` field ending each line of a table that
# grows by appending.
DIGEST_SUFFIX = ".sha256"
JSON_DIGEST_KEY = "content_sha256"
ROW_DIGEST_CHARS = 16     # 64 bits per row: enough against damage and slips (nothing here defends against forgery)


def digest_path(path: str | Path) -> Path:
    """``<path>.sha256``: the sidecar that holds ``path``'s sha256."""
    path = Path(path)
    return path.with_name(path.name + DIGEST_SUFFIX)


def write_digest(path: str | Path) -> Path:
    """Write ``path``'s sidecar (``<sha256>  <name>``, as ``sha256sum`` prints it), atomically; returns it."""
    path = Path(path)
    side = digest_path(path)
    digest = sha256_file(path)
    write_atomic(side, lambda p: p.write_text(f"{digest}  {path.name}\n"))
    return side


def verify_digest(path: str | Path, rebuilt_by: str) -> None:
    """InputError unless ``path``'s bytes match its sidecar (:func:`write_digest`).

    ``rebuilt_by`` names what writes the file again (e.g. "the dvc.yaml stage evaluate_baseline@orca-zara").
    """
    from socialnav.errors import InputError

    path = Path(path)
    side = digest_path(path)
    try:
        text = side.read_text(encoding="ascii", errors="replace")
    except FileNotFoundError:
        raise InputError(f"{path}: no {side.name} beside it (its content digest), so it cannot be checked; "
                         f"rebuild it with {rebuilt_by}") from None
    except OSError as e:
        raise InputError(f"{side}: cannot read: {os_reason(e)}; rebuild it with {rebuilt_by}") from None
    expected = text.split()[0] if text.split() else ""
    if not re.fullmatch(r"[0-9a-f]{64}", expected):
        raise InputError(f"{side}: expected '<sha256>  {path.name}'; rebuild {path.name} with {rebuilt_by}")
    if sha256_file(path) != expected:
        raise InputError(f"{path}: content does not match its digest in {side.name} (damaged or edited); rebuild "
                         f"it with {rebuilt_by}")


def json_digest(obj: object) -> str:
    """sha256 of ``obj``'s canonical JSON (sorted keys, no spaces): the same for every file that parses to it."""
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def with_json_digest(obj: dict) -> dict:
    """``obj`` with :data:`JSON_DIGEST_KEY` added last: the digest of the rest (:func:`json_digest`)."""
    return {**obj, JSON_DIGEST_KEY: json_digest(obj)}


@overload
def check_json_digest(obj: dict, path: str | Path, rebuilt_by: str) -> dict: ...
@overload
def check_json_digest(obj: object, path: str | Path, rebuilt_by: str) -> object: ...
def check_json_digest(obj: object, path: str | Path, rebuilt_by: str) -> object:
    """``obj`` (a JSON file's parsed object) without its :data:`JSON_DIGEST_KEY`, which must match the rest;
    InputError naming ``path`` and ``rebuilt_by`` otherwise (and for an object without one)."""
    from socialnav.errors import InputError

    if not isinstance(obj, dict):
        return obj               # not an object: the reader's own validation names what it expected
    rest = {k: v for k, v in obj.items() if k != JSON_DIGEST_KEY}
    if JSON_DIGEST_KEY not in obj:
        raise InputError(f"{path}: no {JSON_DIGEST_KEY} (its content digest), so it cannot be checked; rebuild it "
                         f"with {rebuilt_by}")
    if obj[JSON_DIGEST_KEY] != json_digest(rest):
        raise InputError(f"{path}: content does not match its {JSON_DIGEST_KEY} (damaged or edited); rebuild it "
                         f"with {rebuilt_by}")
    return rest


def row_digest(fields: list[str]) -> str:
    """The ``row_sha256`` of a table row: the first :data:`ROW_DIGEST_CHARS` hex digits of the sha256 of its
    fields as written, tab-joined."""
    return hashlib.sha256("\t".join(fields).encode()).hexdigest()[:ROW_DIGEST_CHARS]


def write_atomic(path: str | Path, writer: Callable[[Path], object]) -> None:
    with atomic_path(path) as tmp:
        writer(tmp)


def write_json(path: str | Path, obj: object) -> None:
    write_atomic(path, lambda p: p.write_text(json.dumps(obj, indent=2, sort_keys=False) + "\n"))


def write_npz(path: str | Path, arrays: Mapping[str, object]) -> None:
    """Like ``np.savez_compressed``, but byte-identical for identical arrays (atomically).

    numpy stamps every member of the zip with the current time, so rewriting the same arrays
    changes the file and DVC reruns every stage downstream; here each member carries a fixed
    date, in the order given.
    """
    import numpy as np

    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, value in arrays.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.asanyarray(value), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, buf.getvalue())


def read_verified_zip(path: str | Path, what: str, remedy: str) -> bytes:
    """The bytes of the zip file ``path`` after checking every member against its CRC-32.

    ``what`` names the file in messages ("checkpoint"), ``remedy`` says what to do about a bad
    one. InputError if the file is missing, unreadable, not a zip or damaged.
    """
    from socialnav.errors import InputError

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: {what} not found")
    try:
        data = path.read_bytes()
    except OSError as e:
        raise InputError(f"{path}: cannot read {what}: {e.strerror or e}") from None
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            bad = zf.testzip()
    except Exception as e:  # noqa: BLE001 - a damaged zip directory raises many kinds of errors
        raise InputError(f"{path}: damaged {what} (not a readable zip: {e}); {remedy}") from None
    if bad is not None:
        raise InputError(f"{path}: damaged {what} (CRC-32 mismatch in {bad}); {remedy}")
    return data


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


def read_bytes(path: str | Path, what: str, *, missing: str = "not found", hint: str = "",
               error: type[Exception] | None = None) -> bytes:
    """A file's bytes, or ``error`` (InputError by default) naming the file: ``<path>: <missing>`` when there is
    none, ``is a folder; expected <what>``, ``cannot read: <the system's reason>``; ``hint`` ends each message."""
    from socialnav.errors import InputError

    path, error = Path(path), error or InputError
    tail = f"; {hint}" if hint else ""
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise error(f"{path}: {missing}{tail}") from None
    except IsADirectoryError:
        raise error(f"{path}: is a folder; expected {what}{tail}") from None
    except OSError as e:
        raise error(f"{path}: cannot read: {os_reason(e)}{tail}") from None


def decode_text(data: bytes, path: str | Path, what: str, *, hint: str = "", error: type[Exception] | None = None,
                encoding: str = "utf-8") -> str:
    """``data`` read from ``path`` as text (``utf-8-sig`` drops a BOM), or ``error`` naming the file and the first
    bad byte."""
    from socialnav.errors import InputError

    try:
        return data.decode(encoding)
    except UnicodeDecodeError as e:
        tail = f"; {hint}" if hint else ""
        raise (error or InputError)(f"{path}: not UTF-8 text ({e.reason} at byte {e.start}); expected {what}"
                                    f"{tail}") from None


def read_text(path: str | Path, what: str, *, missing: str = "not found", hint: str = "",
              error: type[Exception] | None = None, encoding: str = "utf-8") -> str:
    """A UTF-8 text file's content; every way it cannot be read is one ``error`` (InputError by default) naming
    the file and ``what`` was expected (:func:`read_bytes`, :func:`decode_text`)."""
    data = read_bytes(path, what, missing=missing, hint=hint, error=error)
    return decode_text(data, path, what, hint=hint, error=error, encoding=encoding)


def read_npz(path: str | Path, hint: str = "") -> dict[str, object]:
    """Every array of an ``.npz`` file (as :func:`write_npz` writes it), ``{name: np.ndarray}``; no pickles.

    Each member is read to its end, so zipfile checks its CRC-32 (``np.load`` reads arrays lazily
    and never gets there: a flipped bit would load as a wrong number). Whatever is wrong with the
    file (missing, a folder, empty, truncated, not a zip, a bad CRC, an unreadable array) raises
    InputError naming it; ``hint`` ends the message (``"rerun `socialnav features`"``).
    """
    import struct
    import zlib

    import numpy as np

    from socialnav.errors import InputError

    path = Path(path)
    tail = f"; {hint}" if hint else ""
    try:
        arrays: dict[str, object] = {}
        with zipfile.ZipFile(path) as zf:
            for info in zf.infolist():
                if not info.filename.endswith(".npy") or info.is_dir():
                    raise InputError(f"{path}: member {info.filename!r} is not an array; expected only "
                                     f"<name>.npy members{tail}")
                data = zf.read(info)
                arrays[info.filename[: -len(".npy")]] = np.lib.format.read_array(io.BytesIO(data),
                                                                                allow_pickle=False)
        return arrays
    except InputError:
        raise
    except FileNotFoundError:
        raise InputError(f"{path}: not found{tail}") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder; expected an .npz file{tail}") from None
    except zipfile.BadZipFile as e:
        raise InputError(f"{path}: damaged or not an .npz (zip) file ({e}){tail}") from None
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror or e}{tail}") from None
    except (EOFError, ValueError, KeyError, RuntimeError, NotImplementedError, OverflowError, zlib.error,
            struct.error) as e:
        # EOFError: a member cut short; zlib.error: damaged compressed data; ValueError: a bad .npy header or
        # a pickled object; RuntimeError/NotImplementedError: encrypted or unsupported members.
        detail = f"{type(e).__name__}: {e}" if str(e) else type(e).__name__
        raise InputError(f"{path}: damaged .npz file ({detail}){tail}") from None
