"""Content digests written with a file and checked where it is read."""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path
from typing import overload

from socialnav.io.atomic import write_atomic
from socialnav.io.failures import os_reason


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
