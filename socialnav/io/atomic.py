"""Atomic writes: every artifact is written to a temporary path beside it, then renamed.

A temporary is ``<parent>/.<name>.<pid>.<random>.tmp`` (a file or a folder): the writer's process id is in
its name, so one left by a process that died (``kill -9``, a power cut) is known for what it is and
removed by the next writer (:func:`remove_stale_temps`), while a running writer's are never touched.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import tempfile
import zipfile
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

from socialnav.io.failures import _raise_if_write_failure
from socialnav.io.temps import new_temp, remove_stale_temps, temp_prefix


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
