"""Reading inputs: bytes, text and ``.npz`` archives, each failure one line naming the file and what rebuilds it."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

from socialnav.io.failures import os_reason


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
