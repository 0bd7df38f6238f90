"""Byte-identical ``.rrd`` files for identical content, the viewer's environment, and file checks (rerun 0.41).

What differs between two writes of the same data with rerun-sdk 0.41 (measured):

1. every row id and chunk id: a TUID, wall-clock nanoseconds and a random counter;
2. the row id of each ``SetStoreInfo`` message (the same kind of TUID);
3. the recording properties that ``send_properties=True`` adds (the wall-clock start time);
4. the footer's manifest: the order of its columns and of the keys of their metadata (Rust hash-map
   order, which changes from one write to the next, in one process too).

So every chunk is built here (:func:`send_columns`, :func:`send_static`) with ids derived from the file's
key (:class:`StableIds`: a file name that is unique among the files opened together), nothing adds
properties, and :func:`canonical` rewrites the written bytes: store-info row ids from the key, the
footer's manifest re-encoded with its columns and metadata in one order, the locator at
the end recomputed (offset, length, xxHash32 of the footer with rerun's seed). Anything in the bytes
that is not what rerun 0.41 writes raises :class:`RrdFormatError`, so a rerun upgrade fails the
tests instead of writing files that silently differ.

Rerun's usage analytics: the ``rerun`` binary (viewer and CLI) keeps them off when ``CI`` is set and
``FORCE_RERUN_ANALYTICS`` is not (re_analytics 0.41: "analytics disabled on CI"); :func:`rerun_env` is
the environment of every ``rerun`` process the project starts. The SDK itself records none.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import struct
import subprocess
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr
from rerun.chunk import Chunk

ROW_ID = "rerun.controls.RowId"
BASE_NS = 1_767_225_600_000_000_000      # 2026-01-01T00:00:00Z: the time part of every stable id
RRD_MAGIC = b"RRF2"
FOOTER_MAGIC = b"RRF2FOOT"
FOOTER_SEED = 7_850_921                  # rerun's xxHash32 seed of the footer checksum
KIND_END, KIND_STORE_INFO, KIND_ARROW = 0, 1, 2
COMPRESSION_NONE, COMPRESSION_LZ4 = 1, 2


class RrdFormatError(ValueError):
    """Bytes that are not laid out as rerun 0.41 writes them (so they cannot be made canonical)."""


def rerun_executable() -> str:
    """The ``rerun`` next to this interpreter (the venv's), else the one on PATH."""
    here = Path(sys.executable).parent / "rerun"
    if here.is_file():
        return str(here)
    found = shutil.which("rerun")
    if found is None:
        raise FileNotFoundError("the rerun viewer is not installed (pip install rerun-sdk)")
    return found


def rerun_env(base: dict[str, str] | None = None) -> dict[str, str]:
    """The environment of a ``rerun`` process: ``base`` (default: this one's) with analytics off."""
    env = dict(os.environ if base is None else base)
    env.pop("FORCE_RERUN_ANALYTICS", None)
    env["CI"] = "1"
    return env


# ----------------------------------------------------------------------------- stable ids
class StableIds:
    """Row and chunk ids of one file, a function of its ``key`` and of the order they are taken in.

    A TUID is 16 bytes, big-endian: time (ns) and a counter. Here the time is :data:`BASE_NS` plus
    32 bits of the key's sha256 and the counter starts at 32 more bits of it, shifted up 32: ids
    of different files (the scene layer and the episodes the viewer pools) do not collide, and
    within a file they increase in the order the rows are sent, as rerun's own do.
    """

    def __init__(self, key: str) -> None:
        digest = hashlib.sha256(key.encode()).digest()
        self._time = BASE_NS + int.from_bytes(digest[:4], "big")
        self._base = self._next = (int.from_bytes(digest[4:8], "big") << 32) + (1 << 16)

    def take(self, n: int) -> tuple[int, np.ndarray]:
        """``(time, [n] counters)`` of the next ``n`` ids."""
        start = self._next
        self._next += n
        return self._time, np.arange(start, start + n, dtype=np.uint64)

    def store_info(self, k: int) -> tuple[int, int]:
        """The (time, counter) of the row id of the ``k``-th store-info message: below every row's."""
        return self._time, self._base - 1 - k


def _tuids(time: int, incs: np.ndarray) -> pa.Array:
    raw = np.empty((incs.size, 2), ">u8")
    raw[:, 0] = time
    raw[:, 1] = incs
    return pa.FixedSizeBinaryArray.from_buffers(pa.binary(16), incs.size, [None, pa.py_buffer(raw.tobytes())])


def stable(chunk: Chunk, ids: StableIds) -> Chunk:
    """``chunk`` with its chunk id and row ids taken from ``ids`` (the chunk id first, then one per row)."""
    batch = chunk.to_record_batch()
    col = batch.schema.get_field_index(ROW_ID)
    if col < 0:
        raise RrdFormatError(f"chunk of {chunk.entity_path} has no {ROW_ID} column")
    time, incs = ids.take(batch.num_rows + 1)
    columns = list(batch.columns)
    columns[col] = _tuids(time, incs[1:])
    meta = dict(batch.schema.metadata or {})
    meta[b"rerun:id"] = f"chunk_{time:016X}{int(incs[0]):016x}".encode()
    rebuilt = pa.RecordBatch.from_arrays(columns, schema=batch.schema.with_metadata(meta))
    (out,) = Chunk.from_record_batch(rebuilt)
    if out.id != meta[b"rerun:id"].decode():
        raise RrdFormatError(f"rerun did not keep the chunk id {meta[b'rerun:id']!r} (got {out.id})")
    return out


class StableRecording:
    """A recording stream whose chunks get stable ids (:class:`StableIds` of ``key``): the calls of
    ``rr.RecordingStream`` the project makes, each sent as one chunk."""

    def __init__(self, rec: rr.RecordingStream, key: str) -> None:
        self.rec = rec
        self.ids = StableIds(key)

    def send_columns(self, path: str, indexes: Sequence[rr.TimeColumn], columns: Iterable,
                     strict: bool = True) -> None:
        """Like ``rec.send_columns`` (always strict: bad data raises)."""
        del strict
        self.rec.send_chunks(stable(Chunk.from_columns(path, list(indexes), list(columns)), self.ids))

    def log_static(self, path: str, *archetypes: rr.AsComponents) -> None:
        """Like ``rec.log(path, *archetypes, static=True, strict=True)``: one static row."""
        batches = [b for a in archetypes for b in a.as_component_batches()]
        self.send_columns(path, [], [b.partition([len(b.as_arrow_array())]) for b in batches])

    def send_recording_name(self, name: str) -> None:
        """The recording's name (what ``rec.send_recording_name`` sends), without a start time."""
        self.log_static("/__properties", rr.archetypes.RecordingInfo(name=name))


def stream(recording_id: str) -> rr.RecordingStream:
    """A stream for stable files: no properties (a start time) and no batcher (it would merge chunks,
    minting new ids)."""
    from socialnav.viz.layout import APPLICATION_ID

    return rr.RecordingStream(APPLICATION_ID, recording_id=recording_id, send_properties=False,
                              batcher_config=rr.ChunkBatcherConfig.NEVER())


# ----------------------------------------------------------------------------- canonical bytes
def _varint(data: bytes, i: int) -> tuple[int, int]:
    value = shift = 0
    while True:
        if i >= len(data) or shift > 63:
            raise RrdFormatError("truncated or overlong protobuf varint")
        byte = data[i]
        i += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return value, i


def _pb_fields(data: bytes) -> list[tuple[int, int, Any]]:
    """``(field, wire type, value)`` of a protobuf message: ints for varints, bytes otherwise."""
    out: list[tuple[int, int, Any]] = []   # Any: the value's type follows the wire type
    i = 0
    while i < len(data):
        key, i = _varint(data, i)
        number, wire = key >> 3, key & 7
        value: int | bytes
        if wire == 0:
            value, i = _varint(data, i)
        elif wire == 1:
            value, i = data[i:i + 8], i + 8
        elif wire == 2:
            n, i = _varint(data, i)
            value, i = data[i:i + n], i + n
        elif wire == 5:
            value, i = data[i:i + 4], i + 4
        else:
            raise RrdFormatError(f"protobuf wire type {wire} not expected in an rrd footer")
        if i > len(data):
            raise RrdFormatError("truncated protobuf message")
        out.append((number, wire, value))
    return out


def _pb_varint(value: int) -> bytes:
    out = bytearray()
    while True:
        byte, value = value & 0x7F, value >> 7
        out.append(byte | (0x80 if value else 0))
        if not value:
            return bytes(out)


def _pb_encode(fields: Iterable[tuple[int, int, Any]]) -> bytes:
    out = bytearray()
    for number, wire, value in fields:
        out += _pb_varint(number << 3 | wire)
        if wire == 0:
            out += _pb_varint(int(value))
        elif wire == 2:
            out += _pb_varint(len(value)) + bytes(value)
        else:
            out += bytes(value)
    return bytes(out)


_P1, _P2, _P3, _P4, _P5 = 2654435761, 2246822519, 3266489917, 668265263, 374761393
_M32 = 0xFFFFFFFF


def _rotl(x: int, r: int) -> int:
    return ((x << r) | (x >> (32 - r))) & _M32


def xxh32(data: bytes, seed: int = 0) -> int:
    """xxHash32 of ``data`` (the footer checksum of an rrd file)."""
    p1, p2, m = _P1, _P2, _M32
    n, i = len(data), 0
    if n >= 16:
        v1, v2, v3, v4 = (seed + p1 + p2) & m, (seed + p2) & m, seed & m, (seed - p1) & m
        for a, b, c, d in struct.iter_unpack("<4I", data[: n - n % 16]):
            v1 = (v1 + a * p2) & m
            v1 = ((v1 << 13 | v1 >> 19) & m) * p1 & m
            v2 = (v2 + b * p2) & m
            v2 = ((v2 << 13 | v2 >> 19) & m) * p1 & m
            v3 = (v3 + c * p2) & m
            v3 = ((v3 << 13 | v3 >> 19) & m) * p1 & m
            v4 = (v4 + d * p2) & m
            v4 = ((v4 << 13 | v4 >> 19) & m) * p1 & m
        i = n - n % 16
        h = (_rotl(v1, 1) + _rotl(v2, 7) + _rotl(v3, 12) + _rotl(v4, 18)) & m
    else:
        h = (seed + _P5) & m
    h = (h + n) & m
    while i + 4 <= n:
        (k,) = struct.unpack_from("<I", data, i)
        h = _rotl((h + k * _P3) & m, 17) * _P4 & m
        i += 4
    while i < n:
        h = _rotl((h + data[i] * _P5) & m, 11) * p1 & m
        i += 1
    h ^= h >> 15
    h = h * p2 & m
    h ^= h >> 13
    h = h * _P3 & m
    return h ^ (h >> 16)


_KIND_RANK: dict[bytes | None, int] = {b"control": 0, b"index": 1, b"data": 2}


def _field_key(field: pa.Field) -> tuple:
    meta = field.metadata or {}
    return (_KIND_RANK.get(meta.get(b"rerun:kind"), 3), not field.name.startswith("chunk_"), field.name)


def _canonical_ipc(payload: bytes) -> bytes:
    """An arrow IPC stream with its fields (and every metadata map) in one order, as one batch."""
    try:
        table = pa.ipc.open_stream(payload).read_all()
    except pa.ArrowInvalid as e:
        raise RrdFormatError(f"footer manifest is not an arrow IPC stream ({e})") from None
    order = sorted(range(table.num_columns), key=lambda i: _field_key(table.schema.field(i)))
    fields = [table.schema.field(i) for i in order]
    fields = [f.with_metadata(dict(sorted((f.metadata or {}).items()))) for f in fields]
    schema = pa.schema(fields, metadata=dict(sorted((table.schema.metadata or {}).items())))
    table = pa.Table.from_arrays([table.column(i) for i in order], schema=schema).combine_chunks()
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, schema) as writer:
        if table.num_rows:
            writer.write_table(table)
    return sink.getvalue().to_pybytes()


def _canonical_part(part: bytes) -> bytes:
    """A footer ``DataframePart`` (version, payload, compression, uncompressed size) re-encoded (LZ4 block)."""
    fields = {n: v for n, _, v in _pb_fields(part)}
    if set(fields) != {1, 2, 3, 4}:
        raise RrdFormatError(f"footer dataframe part with fields {sorted(fields)}, expected [1, 2, 3, 4]")
    payload = fields[2]
    if fields[3] == COMPRESSION_LZ4:
        payload = pa.Codec("lz4_raw").decompress(payload, decompressed_size=fields[4], asbytes=True)
    elif fields[3] != COMPRESSION_NONE:
        raise RrdFormatError(f"footer compression {fields[3]} unknown")
    payload = _canonical_ipc(payload)
    packed = pa.Codec("lz4_raw").compress(payload, asbytes=True)
    return _pb_encode([(1, 0, fields[1]), (2, 2, packed), (3, 0, COMPRESSION_LZ4), (4, 0, len(payload))])


def _canonical_manifest(manifest: bytes) -> bytes:
    out = []
    for number, wire, value in _pb_fields(manifest):
        if number == 2 and wire == 2:          # the sorbet schema: {1: arrow IPC stream}
            (sub,) = _pb_fields(value)
            if sub[:2] != (1, 2):
                raise RrdFormatError("footer schema without its arrow IPC stream")
            value = _pb_encode([(1, 2, _canonical_ipc(sub[2]))])
        elif number == 4 and wire == 2:        # the manifest's rows, one per chunk
            value = _canonical_part(value)
        elif number not in (1, 3):
            raise RrdFormatError(f"footer manifest field {number} unknown")
        out.append((number, wire, value))
    return _pb_encode(out)


def canonical(data: bytes, key: str) -> bytes:
    """The bytes of an rrd file (as rerun 0.41 writes them) with everything that is not content fixed.

    ``key`` gives the store-info row ids (:class:`StableIds`). Chunks must already have stable ids
    (they are kept as written); the footer is rebuilt as described in the module docstring.
    """
    if data[:4] != RRD_MAGIC or len(data) < 12:
        raise RrdFormatError("not an rrd file (no RRF2 header)")
    out = bytearray(data[:12])
    ids = StableIds(key)
    off, end_body, infos = 12, None, 0
    while off < len(data):
        if off + 16 > len(data):
            raise RrdFormatError(f"truncated message header at byte {off}")
        kind, n = struct.unpack_from("<QQ", data, off)
        body = data[off + 16:off + 16 + n]
        if len(body) != n:
            raise RrdFormatError(f"truncated message at byte {off}")
        off += 16 + n
        if kind == KIND_STORE_INFO:
            # {1: row id {1: fixed64 time, 2: fixed64 counter}, 2: store info}
            if body[:3] != b"\x0a\x12\x09" or body[11:12] != b"\x11":
                raise RrdFormatError("store-info message without its row id first")
            time, inc = ids.store_info(infos)
            infos += 1
            body = body[:3] + struct.pack("<Q", time) + b"\x11" + struct.pack("<Q", inc) + body[20:]
        elif kind == KIND_END:
            footer = [(num, wire, _canonical_manifest(v) if num == 1 else v) for num, wire, v in _pb_fields(body)]
            if any(num != 1 for num, _, _ in footer):
                raise RrdFormatError("footer with fields other than manifests")
            body = _pb_encode(footer)
            end_body = len(out) + 16
        elif kind != KIND_ARROW:
            raise RrdFormatError(f"message kind {kind} not expected in a recording")
        out += struct.pack("<QQ", kind, len(body)) + body
        if kind == KIND_END:
            break
    tail = data[off:]
    if end_body is None or len(tail) != 32 or tail[20:28] != FOOTER_MAGIC:
        raise RrdFormatError("no footer locator (RRF2FOOT) after the end message")
    body = bytes(out[end_body:])
    out += struct.pack("<QQI", end_body, len(body), xxh32(body, FOOTER_SEED)) + FOOTER_MAGIC + tail[28:]
    return bytes(out)


# ----------------------------------------------------------------------------- checks
def verify(files: Sequence[Path], rerun: str | None = None, timeout: float = 120.0) -> str | None:
    """None if ``rerun rrd verify`` accepts every file, else its complaint (the last lines it printed)."""
    try:
        res = subprocess.run([rerun or rerun_executable(), "rrd", "verify", *map(str, files)], env=rerun_env(),
                             capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return f"`rerun rrd verify` did not finish within {timeout:.0f} s"
    if res.returncode == 0:
        return None
    lines = [ln.strip() for ln in (res.stderr + res.stdout).splitlines() if ln.strip()]
    return " / ".join(lines[-3:]) or f"`rerun rrd verify` exited with code {res.returncode}"
