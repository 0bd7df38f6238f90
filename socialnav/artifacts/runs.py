"""Training runs: ``<models>/<method>/seeds/seed_<k>/`` (checkpoints, history, ``run.json``) and the models folder."""

from __future__ import annotations

import dataclasses
import errno
import fcntl
import math
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

from pydantic import (
    AfterValidator,
    Field,
    StrictInt,
    StrictStr,
)

from socialnav.errors import InputError
from socialnav.io import (
    atomic_path,
    read_verified_zip,
    write_json,
)

if TYPE_CHECKING:  # pragma: no cover
    pass
from socialnav.artifacts.base import (
    CHECKPOINT_DIR,
    CHECKPOINT_REMEDY,
    HISTORY_COLUMNS,
    HISTORY_FILE,
    LOCK_FILE,
    RUN_FILE,
    SELECTION_FILE,
    Number,
    expected,
    read_json,
    validate_json,
)


@dataclass(frozen=True)
class RunFolder:
    """One training run (one method, one seed): checkpoints, ``history.tsv`` and ``run.json``."""

    path: Path

    @property
    def checkpoints_dir(self) -> Path:
        return Path(self.path) / CHECKPOINT_DIR

    @property
    def history_path(self) -> Path:
        return Path(self.path) / HISTORY_FILE

    @property
    def summary_path(self) -> Path:
        return Path(self.path) / RUN_FILE

    def checkpoint(self, iteration: int) -> Path:
        return self.checkpoints_dir / f"iter_{int(iteration)}.pt"

    def checkpoints(self) -> dict[int, Path]:
        """``{iteration: path}`` of the checkpoints present, by iteration."""
        if not self.checkpoints_dir.is_dir():
            return {}
        found = {}
        for p in self.checkpoints_dir.iterdir():
            stem = p.name.removeprefix("iter_").removesuffix(".pt")
            if p.name.startswith("iter_") and p.name.endswith(".pt") and stem.isdigit():
                found[int(stem)] = p
        return dict(sorted(found.items()))

    def existing_checkpoint(self, iteration: int) -> Path:
        """The checkpoint of ``iteration``, CRC-checked; InputError if it is not there or damaged."""
        path = self.checkpoint(iteration)
        if not path.is_file():
            raise InputError(f"{path}: checkpoint of iteration {iteration} not found (run `socialnav train`)")
        read_verified_zip(path, "checkpoint", CHECKPOINT_REMEDY)
        return path

    def write_history(self, rows: list[dict]) -> None:
        """``history.tsv`` atomically, floats in full precision (``repr``): :data:`HISTORY_COLUMNS`, then the
        trainer's own columns (those of the first row, in its order)."""
        columns = [*HISTORY_COLUMNS, *(c for c in (rows[0] if rows else {}) if c not in HISTORY_COLUMNS)]
        lines = ["\t".join(columns)]
        lines += ["\t".join(_fmt(row[c]) for c in columns) for row in rows]
        with atomic_path(self.history_path) as tmp:
            tmp.write_text("\n".join(lines) + "\n")

    def read_history(self) -> list[dict]:
        """Rows of ``history.tsv``: ``iteration`` int, every other column float; InputError naming file:line."""
        path = self.history_path
        if not path.is_file():
            raise InputError(f"{path}: training history not found (run `socialnav train`)")
        lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
        if not lines:
            raise InputError(f"{path}: empty history (expected a header {list(HISTORY_COLUMNS)})")
        header = lines[0].split("\t")
        missing = [c for c in HISTORY_COLUMNS if c not in header]
        if missing:
            raise InputError(f"{path}: header lacks column(s) {missing}; expected {list(HISTORY_COLUMNS)}")
        rows = []
        for n, line in enumerate(lines[1:], start=2):
            cells = line.split("\t")
            if len(cells) != len(header):
                raise InputError(f"{path}:{n}: expected {len(header)} tab-separated values, got {len(cells)}")
            try:
                row = {c: float(v) for c, v in zip(header, cells)}
                row["iteration"] = int(cells[header.index("iteration")])
            except ValueError as e:
                raise InputError(f"{path}:{n}: {e}") from None
            rows.append(row)
        return rows

    def write_summary(self, summary: RunSummary | dict) -> None:
        """``run.json`` (a :class:`RunSummary`; a dict is written as it is, for tests of damaged files)."""
        write_json(self.summary_path, summary.to_json() if isinstance(summary, RunSummary) else summary)

    @contextmanager
    def lock(self) -> Iterator[None]:
        """Hold the run folder for one writer: a second one fails at once, naming the holder's PID.

        An advisory ``flock`` on ``<run>/.socialnav.lock``: the kernel drops it when the holder
        exits, however it exits (``kill -9`` too), so a stale lock file never blocks a resume.
        """
        Path(self.path).mkdir(parents=True, exist_ok=True)
        path = Path(self.path) / LOCK_FILE
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as e:
                if e.errno not in (errno.EAGAIN, errno.EACCES):
                    raise
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                raise InputError(f"{self.path}: another training run (PID {holder}) is writing this run folder; "
                                 "wait for it to finish or stop it") from None
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            yield      # the file stays (removing it would let a waiter lock a deleted inode)
        finally:
            os.close(fd)   # releases the lock

    def read_summary(self) -> dict:
        return read_json(self.summary_path)


RUN_REMEDY = "rerun `socialnav train` for it (it resumes from its last good checkpoint)"


def _history_row(row: dict) -> dict:
    missing = [c for c in HISTORY_COLUMNS if c not in row]
    if missing:
        raise expected(f"expected a history row with the columns {list(HISTORY_COLUMNS)}, lacks {missing}")
    return row


@dataclass(frozen=True)
class CheckpointMeta:
    """What a checkpoint says about itself, beside its state dicts (``socialnav.rl.checkpoint``): the run it
    belongs to and the history row of its iteration. Every read of a checkpoint validates these keys, so a
    damaged or hand-made file fails naming the key, never later as a KeyError."""

    format: StrictInt
    method: StrictStr
    seed: Annotated[StrictInt, Field(ge=0)]
    iteration: Annotated[StrictInt, Field(ge=0)]
    feature_set: StrictStr
    dims: dict[StrictStr, StrictInt]
    hidden: dict[StrictStr, StrictInt | StrictStr | None]
    fingerprint: StrictStr
    row: Annotated[dict[StrictStr, StrictInt | Number], AfterValidator(_history_row)]

    def __post_init__(self) -> None:
        for key in ("features", "state"):
            if key not in self.dims:
                raise ValueError(f"key 'dims': expected the keys 'features' and 'state', lacks {key!r}")
        if "policy" not in self.hidden:
            raise ValueError("key 'hidden': expected the key 'policy'")

    @classmethod
    def of(cls, checkpoint: dict, path: str | Path) -> CheckpointMeta:
        """The metadata of a loaded checkpoint dict, validated; InputError naming ``path`` and the key."""
        names = [f.name for f in dataclasses.fields(cls)]
        return validate_json(cls, {k: checkpoint[k] for k in names if k in checkpoint}, Path(path))


@dataclass(frozen=True)
class RunSummary:
    """``run.json``: what a finished training run computed (written last by `train`: no run.json, no finished run).

    Only what the run determines, so identical runs write identical bytes: no timings. ``params`` holds the
    sections the run read (env, features, rl, the trainer's own, the train.* keys of the fingerprint), so the
    seeds of one method can be checked to be of one configuration; ``fingerprint`` is each checkpoint's.
    """

    method: StrictStr
    seed: StrictInt
    feature_set: StrictStr
    scenes: list[StrictStr]
    dims: dict[StrictStr, StrictInt]
    hidden: dict[StrictStr, StrictInt | StrictStr | None]
    n_pedestrians: Annotated[StrictInt, Field(ge=0)]
    iterations: Annotated[StrictInt, Field(ge=0)]
    params: dict[StrictStr, dict]
    fingerprint: StrictStr

    def to_json(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def read(cls, path: str | Path, method: str, seed: int) -> RunSummary:
        """``run.json`` of a finished run of ``method`` and ``seed``; InputError naming the file, the key and what
        was expected otherwise (not found: the run did not finish)."""
        path = Path(path)
        if not path.is_file():
            raise InputError(f"{path}: not found: the training run did not finish (interrupted?); {RUN_REMEDY}")
        obj = read_json(path)
        for key, want in (("method", method), ("seed", seed)):
            if obj.get(key) != want:
                raise InputError(f"{path}: a run of {key} {repr(obj.get(key))[:40]}, expected {want!r} (its folder); "
                                 f"copied from another run? {RUN_REMEDY}")
        try:
            return validate_json(cls, obj, path)
        except InputError as e:
            raise InputError(f"{e}; {RUN_REMEDY}") from None


@dataclass(frozen=True)
class TrainTimings:
    """Wall times of one training run (its own DVC output, outside the run folder): JSON ::

        {"iterations_s": {"<k>": s, ...}, "processes": [{"resumed_from": k | null, "process_s": s,
         "num_threads": n}, ...]}

    Each process adds the iterations it ran; an unreadable file is started afresh (timings are
    measurements, not results).
    """

    path: Path

    def read(self) -> dict:
        try:
            obj = read_json(self.path)
            if isinstance(obj.get("iterations_s"), dict) and isinstance(obj.get("processes"), list):
                return obj
        except InputError:
            pass
        return {"iterations_s": {}, "processes": []}

    def add(self, iterations_s: dict[int, float], **process: object) -> dict:
        obj = self.read()
        merged = {int(k): float(v) for k, v in obj["iterations_s"].items()} | iterations_s
        obj = {"iterations_s": {str(k): v for k, v in sorted(merged.items())},
               "processes": [*obj["processes"], process]}
        write_json(self.path, obj)
        return obj


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return str(value)


@dataclass(frozen=True)
class MethodModels:
    """Everything trained for one method: ``<models>/<method>/seeds/seed_<k>/`` and ``selected.json``."""

    models: Path
    method: str

    @property
    def path(self) -> Path:
        return Path(self.models) / self.method

    @property
    def runs(self) -> Path:
        """The folder that holds one run folder per seed (dvc.yaml's ``--runs``)."""
        return self.path / "seeds"

    @property
    def selection(self) -> Path:
        return self.path / SELECTION_FILE

    def run(self, seed: int) -> RunFolder:
        return run_folder(self.runs, seed)


def run_folder(runs: str | Path, seed: int) -> RunFolder:
    """The run folder of ``seed`` in a folder of runs: ``<runs>/seed_<k>``."""
    return RunFolder(Path(runs) / f"seed_{int(seed)}")
