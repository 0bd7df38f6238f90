"""The on-disk contracts between stages: one layout, typed readers and writers, no fallbacks.

Every path a stage reads or writes is built here (dvc.yaml spells the same layout and passes
each stage its exact folders)::

    <scenes>/<scene>.parquet, <scene>.json                 ScenesFolder      (parse)
    <features>/<feature_set>/<scene>.npz, summary.json     FeaturesFolder, FeatureSetFolder (features)
    <models>/<method>/seeds/seed_<k>/                      RunFolder         (train, one seed)
        checkpoints/iter_<i>.pt, history.tsv, run.json
    <models>/<method>/selected.json                        Selection         (select)
    <eval>/<method>/<dataset>/episodes.parquet, metrics.json   EvalFolder    (evaluate)
        crowd_<crowd>/episodes.parquet, metrics.json       crowd_folder      (evaluate --crowd: compare_*)
    <recordings>/<method>/<dataset>/index.parquet, *.rrd   RecordingsFolder, build_recordings_index (evaluate, record)
    <recordings>/scenes/<dataset>/<scene>.rrd              scene_layer_path  (record --scene-layer)

Readers validate what they read and raise :class:`~socialnav.errors.InputError` naming the
file (and line or key) and what was expected; writers are atomic (``socialnav.io``). A JSON
artifact is validated by pydantic (as the params are, ``socialnav.config``): its dataclass's field
types say what each key must be (:func:`validate_json`). This module imports no torch and nothing
above ``socialnav.data``: any layer may use it.
"""

from __future__ import annotations

import dataclasses
import errno
import fcntl
import hashlib
import io
import json
import math
import os
import re
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TypeVar, cast, get_args, get_origin, get_type_hints

import pandas as pd
from pydantic import (
    AfterValidator,
    BeforeValidator,
    Field,
    StrictFloat,
    StrictInt,
    StrictStr,
    TypeAdapter,
    ValidationError,
)
from pydantic_core import ErrorDetails, PydanticCustomError

from socialnav.errors import InputError
from socialnav.io import (
    Staged,
    atomic_path,
    check_json_digest,
    read_bytes,
    read_text,
    read_verified_zip,
    sha256_file,
    verify_digest,
    with_json_digest,
    write_digest,
    write_json,
)
from socialnav.methods import SELECTION_RULES

if TYPE_CHECKING:  # pragma: no cover
    from socialnav.data.scene import Scene

SELECT_BY = tuple(SELECTION_RULES)   # the selection rules (socialnav.methods, socialnav.selection)
# The columns every trainer writes (the policy solver's losses under neutral names: A2C's or PPO's); a trainer may
# add its own after them (the same in every row). No timings: same run, same bytes.
HISTORY_COLUMNS = ("iteration", "svf_diff", "mean_return", "goal_rate", "collision_rate", "timeout_rate",
                   "solver_policy_loss", "solver_value_loss", "solver_entropy")
CHECKPOINT_DIR = "checkpoints"
CHECKPOINT_REMEDY = ("delete it (and the later ones) and rerun `socialnav train`: it resumes from the last good "
                     "checkpoint")
HISTORY_FILE = "history.tsv"
RUN_FILE = "run.json"
LOCK_FILE = ".socialnav.lock"   # .dvcignore'd: never part of an output's hash
SELECTION_FILE = "selected.json"
EPISODES_FILE = "episodes.parquet"
EPISODES_DIGEST_KEY = "episodes_sha256"   # in metrics.json: the sha256 of the episodes.parquet beside it
METRICS_FILE = "metrics.json"
RECORDINGS_INDEX = "index.parquet"
METRIC_STATS = ("mean", "boot_lo", "boot_hi", "seed_lo", "seed_hi", "n_seeds", "per_seed")


def read_json(path: str | Path) -> dict:
    """A JSON object from ``path``; InputError naming the file if it is missing, unreadable or not an object."""
    path = Path(path)
    text = read_text(path, "a JSON file", encoding="utf-8-sig")   # a BOM (a hand edit) is dropped
    try:
        obj = json.loads(text)
    except (ValueError, RecursionError) as e:   # JSONDecodeError, an integer of > 4300 digits, deep nesting
        raise InputError(f"{path}: not valid JSON: {' '.join(str(e).split()) or type(e).__name__}") from None
    if not isinstance(obj, dict):
        raise InputError(f"{path}: expected a JSON object, got {type(obj).__name__}")
    return obj


# ----------------------------------------------------------------------------- JSON validation
# The field types of a JSON artifact's dataclass: strict (a bool is not an int, "3" is not 3), an int is a float.
Number = StrictFloat
T = TypeVar("T")


def expected(text: str) -> PydanticCustomError:
    """A validation error whose message is ``text`` (``expected ...``), for an ``Annotated`` validator to raise."""
    return PydanticCustomError("socialnav", "{text}", {"text": text})


def _sha256(value: str) -> str:
    if len(value) != 64 or any(c not in "0123456789abcdef" for c in value):
        raise expected(f"expected a sha256 (64 hex digits), got {value[:80]!r}")
    return value


Sha256 = Annotated[StrictStr, AfterValidator(_sha256)]


@cache
def _adapter(kind: type) -> TypeAdapter:
    return TypeAdapter(kind)


def validate_json(kind: type[T], obj: dict, path: Path) -> T:
    """``obj`` (a JSON object read from ``path``) as the dataclass ``kind``, validated by pydantic against its field
    types (and its ``__post_init__``); InputError naming the file, the first bad key and what was expected."""
    try:
        return _adapter(cast(type, kind)).validate_python(obj)   # cast: mypy does not see type[T] as Hashable
    except ValidationError as e:
        raise InputError(f"{path}: {_describe(kind, e.errors()[0])}") from None


def _plain(kind: Any) -> Any:
    while get_origin(kind) is Annotated:
        kind = get_args(kind)[0]
    return kind


def _describe(kind: type, error: ErrorDetails) -> str:
    """``key <where>: expected <what>, got <value>`` of one pydantic error, ``<where>`` as ``seeds['0'].'iteration'``
    (JSON keys as written), ``<what>`` from the error or else from the type the key has in ``kind``."""
    loc = [part for part in error["loc"] if part != "[key]"]     # a bad dict key: named by the key itself
    where: list[str] = []
    here: Any = kind
    for part in loc:
        here = _plain(here)
        if dataclasses.is_dataclass(here):
            where.append(repr(part) if not where else f".{part!r}")
            here = get_type_hints(here, include_extras=True)[cast(str, part)]   # a dataclass's key: a field name
        else:   # a dict (its value type) or a list/tuple (its item type)
            where.append(f"[{part!r}]")
            args = get_args(here)
            here = args[-1] if get_origin(here) is dict else (args[0] if args else Any)
    if len(where) > 1 and where[0].startswith("'"):
        where[0] = where[0][1:-1]          # seeds['0'], not 'seeds'['0']
    key = f"key {''.join(where)}: " if where else ""
    kind_, ctx, got = error["type"], error.get("ctx") or {}, repr(error.get("input"))[:80]
    if kind_ == "socialnav":
        return key + ctx["text"]
    if kind_ == "value_error":      # __post_init__: its message names the key
        return key + str(ctx["error"])
    if kind_ == "greater_than_equal":
        return f"{key}expected >= {ctx['ge']}, got {got}"
    what = _type_name(here)
    return f"{key}expected {what}, got nothing (missing)" if kind_ == "missing" else f"{key}expected {what}, got {got}"


def _type_name(kind: Any) -> str:
    kind = _plain(kind)
    if dataclasses.is_dataclass(kind):
        return f"an object {{{', '.join(f.name for f in dataclasses.fields(kind))}}}"
    kind = get_origin(kind) or kind
    return {int: "int", float: "int/float", str: "str", bool: "bool", dict: "dict", list: "list",
            tuple: "list"}.get(kind, getattr(kind, "__name__", str(kind)))


# ----------------------------------------------------------------------------- scenes
@dataclass(frozen=True)
class ScenesFolder:
    """Parsed scenes: ``<scene>.parquet`` (the tracks) and ``<scene>.json`` (metadata, with the parquet's sha256).

    ``fps``: ``data.fps`` of the params; every scene loaded must have been parsed at it (None: not checked).
    """

    path: Path
    fps: float | None = None

    def parquet(self, name: str) -> Path:
        return Path(self.path) / f"{name}.parquet"

    def metadata_path(self, name: str) -> Path:
        return Path(self.path) / f"{name}.json"

    def sha256(self, name: str) -> str:
        """Digest of ``<scene>.parquet`` (the expert features record it; train checks it)."""
        try:
            return sha256_file(self.parquet(name))
        except FileNotFoundError:
            raise InputError(f"{self.parquet(name)}: scene file not found (run `socialnav parse`)") from None
        except OSError as e:
            raise InputError(f"{self.parquet(name)}: cannot read: {e.strerror or e}") from None

    def load(self, name: str) -> Scene:
        """The scene ``name``, checked against its recorded sha256 (and ``fps``); InputError naming the file if it
        is missing, malformed, damaged or edited."""
        from socialnav.data.scene import Scene, SceneError

        try:
            return Scene.load(self.parquet(name), fps=self.fps)
        except SceneError as e:
            raise InputError(str(e)) from None

    def save(self, scene: Scene, metadata: dict | None = None) -> None:
        """``<scene>.parquet`` and ``<scene>.json`` (``metadata``, default ``scene.metadata()``, with the parquet's
        ``parquet_sha256``), each atomically, the parquet first: a json always describes the parquet beside it
        or is refused with it."""
        table = scene.to_table()
        with atomic_path(self.parquet(scene.name)) as tmp:
            table.to_parquet(tmp, index=False)
            digest = sha256_file(tmp)
        meta = dict(scene.metadata() if metadata is None else metadata)
        meta["parquet_sha256"] = digest
        write_json(self.metadata_path(scene.name), meta)

    def load_all(self, names: Iterable[str]) -> dict[str, Scene]:
        return {name: self.load(name) for name in names}

    def metadata(self, name: str) -> dict | None:
        """``<scene>.json``, or None where it does not exist."""
        path = self.metadata_path(name)
        return read_json(path) if path.is_file() else None


@dataclass(frozen=True)
class FeatureSetFolder:
    """One feature set's expert demonstrations: ``<scene>.npz`` per scene and ``summary.json``."""

    path: Path

    def expert(self, scene: str) -> Path:
        return Path(self.path) / f"{scene}.npz"

    @property
    def summary_path(self) -> Path:
        return Path(self.path) / "summary.json"


@dataclass(frozen=True)
class FeaturesFolder:
    """All precomputed features: ``<root>/<feature_set>/`` (:class:`FeatureSetFolder`)."""

    path: Path

    def feature_set(self, name: str) -> FeatureSetFolder:
        return FeatureSetFolder(Path(self.path) / name)

    def expert(self, feature_set: str, scene: str) -> Path:
        return self.feature_set(feature_set).expert(scene)


# ----------------------------------------------------------------------------- training runs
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


# ----------------------------------------------------------------------------- selection
@dataclass(frozen=True)
class SeedChoice:
    """The iteration kept for one seed, with the history values it was chosen by, the sha256 of its checkpoint
    and the fingerprint of its run (``evaluate`` uses nothing else: socialnav.selection.checked.verified_checkpoints).
    The field types are what ``selected.json`` must hold (:func:`validate_json`)."""

    iteration: Annotated[StrictInt, Field(ge=0)]
    svf_diff: Number
    goal_rate: Number
    checkpoint_sha256: Sha256
    fingerprint: StrictStr


def _seed_key(key: object) -> object:
    """A seed as a key of ``selected.json``'s ``seeds``: an integer written as a string ("0", "-1")."""
    if isinstance(key, bool) or not (isinstance(key, int) or isinstance(key, str) and key.lstrip("-").isdigit()):
        raise expected("expected an integer seed -> {iteration, svf_diff, goal_rate, checkpoint_sha256, fingerprint}")
    return int(key)


@dataclass(frozen=True)
class Selection:
    """``selected.json``: per seed the iteration to evaluate (not a path: the run folder is given apart)."""

    method: StrictStr
    select_by: StrictStr
    seeds: dict[Annotated[int, BeforeValidator(_seed_key)], SeedChoice]
    best_seed: StrictInt

    def __post_init__(self) -> None:
        if self.select_by not in SELECT_BY:
            raise ValueError(f"key 'select_by': expected one of {list(SELECT_BY)}, got {self.select_by!r}")
        if not self.seeds:
            raise ValueError("key 'seeds': expected at least one seed")
        if self.best_seed not in self.seeds:
            raise ValueError(f"key 'best_seed': {self.best_seed} is not one of the seeds {sorted(self.seeds)}")

    def to_json(self) -> dict:
        return {"method": self.method, "select_by": self.select_by,
                "seeds": {str(k): {"iteration": c.iteration, "svf_diff": c.svf_diff, "goal_rate": c.goal_rate,
                                   "checkpoint_sha256": c.checkpoint_sha256, "fingerprint": c.fingerprint}
                          for k, c in sorted(self.seeds.items())},
                "best_seed": self.best_seed}

    def write(self, path: str | Path) -> None:
        write_json(path, with_json_digest(self.to_json()))   # with its content digest, checked where it is read

    @classmethod
    def read(cls, path: str | Path, method: str | None = None) -> Selection:
        """Read and validate ``selected.json`` (of ``method`` when given); InputError naming the file and key."""
        path = Path(path)
        if not path.is_file():
            hint = f"; run `socialnav select --method {method}` first" if method else ""
            raise InputError(f"{path}: selection not found{hint}")
        from socialnav.stages import rebuild_with, stage_of_selection

        obj = check_json_digest(read_json(path), path, rebuild_with(stage_of_selection(path)))
        selection = validate_json(cls, obj, path)
        if method is not None and selection.method != method:
            raise InputError(f"{path}: selection of method {selection.method!r}, expected {method!r}")
        return selection

    def checkpoints(self, runs: str | Path, seeds: Iterable[int]) -> dict[int, Path]:
        """``{seed: checkpoint}`` for ``seeds`` in the folder of runs ``runs`` (present, CRC-checked); InputError naming
        what is missing. ``socialnav.selection.checked.verified_checkpoints`` also checks they are the ones selected."""
        seeds = list(seeds)
        missing = [s for s in seeds if s not in self.seeds]
        if missing:
            raise InputError(f"selection of {self.method}: no selected iteration for seed(s) {missing} "
                             f"(it lists {sorted(self.seeds)}); rerun `socialnav select`")
        return {s: run_folder(runs, s).existing_checkpoint(self.seeds[s].iteration) for s in seeds}


# ----------------------------------------------------------------------------- evaluation
def _metric_stats(stats: object) -> object:
    if not isinstance(stats, dict) or "mean" not in stats:
        raise expected(f"expected an object with {list(METRIC_STATS)}")
    return stats


def _seed_list(seeds: object) -> object:
    if not isinstance(seeds, (list, tuple)) or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds):
        raise expected(f"expected a list of integers, got {seeds!r}"[:200])
    return seeds


@dataclass(frozen=True)
class EvalMetrics:
    """``metrics.json`` of one method on one dataset (the field types: what the file must hold,
    :func:`validate_json`)."""

    method: StrictStr
    dataset: StrictStr
    n_episodes: StrictInt            # per seed
    n_rows: StrictInt                # all seeds
    seeds: Annotated[tuple[int, ...], BeforeValidator(_seed_list)]
    # name -> {mean, boot_lo, boot_hi, seed_lo, seed_hi, n_seeds, per_seed}
    metrics: dict[str, Annotated[dict, BeforeValidator(_metric_stats)]]

    def to_json(self) -> dict:
        return {"method": self.method, "dataset": self.dataset, "n_episodes": self.n_episodes,
                "n_rows": self.n_rows, "seeds": list(self.seeds), "metrics": self.metrics}

    @classmethod
    def from_json(cls, obj: dict, path: Path) -> EvalMetrics:
        """``metrics.json``'s object, validated; InputError naming ``path`` and the key."""
        return validate_json(cls, obj, path)


@dataclass(frozen=True)
class EvalFolder:
    """The evaluation of one method on one dataset: ``episodes.parquet`` and ``metrics.json``."""

    path: Path

    @property
    def episodes_path(self) -> Path:
        return Path(self.path) / EPISODES_FILE

    @property
    def metrics_path(self) -> Path:
        return Path(self.path) / METRICS_FILE

    def write(self, episodes: pd.DataFrame, metrics: EvalMetrics) -> None:
        """Both files, each atomically; episodes first, so a metrics.json always has its episodes."""
        with Staged() as staged:
            self.stage(staged, episodes, metrics)

    def stage(self, staged: Staged, episodes: pd.DataFrame, metrics: EvalMetrics) -> None:
        """Write both files beside their places (``staged.commit()`` puts them there, episodes first). metrics.json
        carries the episodes table's sha256 (:data:`EPISODES_DIGEST_KEY`) under its own content digest, so a
        changed byte of either is refused where it is read."""
        buf = io.BytesIO()
        episodes.to_parquet(buf, index=False)
        table = buf.getvalue()
        staged.write(self.episodes_path, lambda p: p.write_bytes(table))
        obj = with_json_digest({**metrics.to_json(), EPISODES_DIGEST_KEY: hashlib.sha256(table).hexdigest()})
        staged.write(self.metrics_path, lambda p: p.write_text(json.dumps(obj, indent=2) + "\n"))

    def _checked_metrics(self) -> dict:
        return check_json_digest(read_json(self.metrics_path), self.metrics_path, evaluate_stage_of(self.path))

    def read_metrics(self) -> EvalMetrics:
        obj = self._checked_metrics()
        obj.pop(EPISODES_DIGEST_KEY, None)
        return EvalMetrics.from_json(obj, self.metrics_path)

    def read_episodes(self) -> pd.DataFrame:
        """The episodes table, checked against the sha256 its verified metrics.json holds; InputError naming the
        file and the stage that rewrites it otherwise."""
        remedy = evaluate_stage_of(self.path)
        data = read_bytes(self.episodes_path, "an episodes table", hint=f"rebuild it with {remedy}")
        expected = self._checked_metrics().get(EPISODES_DIGEST_KEY)
        if not isinstance(expected, str):
            raise InputError(f"{self.metrics_path}: no {EPISODES_DIGEST_KEY} (written by an older socialnav), so "
                             f"{self.episodes_path.name} cannot be checked; rebuild both with {remedy}")
        if hashlib.sha256(data).hexdigest() != expected:
            raise InputError(f"{self.episodes_path}: content does not match the {EPISODES_DIGEST_KEY} of "
                             f"{self.metrics_path.name} (damaged or edited); rebuild it with {remedy}")
        try:
            return pd.read_parquet(io.BytesIO(data))
        except Exception as e:  # pyarrow raises several types for a corrupt file
            raise InputError(f"{self.episodes_path}: cannot read episodes table: {e}") from None


def evaluate_stage_of(folder: str | Path) -> str:
    """What rebuilds an evaluation or recordings folder (:func:`socialnav.stages.stage_of_eval_folder`), for
    messages."""
    from socialnav.stages import rebuild_with, stage_of_eval_folder

    return rebuild_with(stage_of_eval_folder(folder))


def eval_folder(eval_root: str | Path, method: str, dataset: str) -> EvalFolder:
    """``<eval>/<method>/<dataset>``."""
    return EvalFolder(Path(eval_root) / method / dataset)


def crowd_folder(eval_root: str | Path, method: str, dataset: str, crowd: str) -> EvalFolder:
    """``<eval>/<method>/<dataset>/crowd_<crowd>``: the comparison against another crowd (``eval.compare_crowds``;
    outcomes only, no drift), inside the main evaluation's folder so the report's one dependency covers it."""
    return EvalFolder(Path(eval_root) / method / dataset / f"crowd_{crowd}")


# ----------------------------------------------------------------------------- recordings
# One episode, in the episodes table and in the recordings index (the join's keys).
EPISODE_KEYS = ("method", "dataset", "seed", "scene", "ped_id")
# What `socialnav view` needs to lay several files out: time span, area, which plots have data.
RECORDINGS_INDEX_EXTRA = ("first_frame", "last_frame", "x_min", "y_min", "x_max", "y_max", "has_actions",
                          "has_reward")
# A recordings-index row as written (socialnav.viz.episode.index_row; the writer adds ``bytes``).
RECORDINGS_INDEX_COLUMNS = ("file", *EPISODE_KEYS, "outcome", "collided", "contact_events", "n_steps",
                            *RECORDINGS_INDEX_EXTRA)


def build_recordings_index(rows: list[dict], episodes: pd.DataFrame | None) -> pd.DataFrame:
    """The recordings index: ``rows`` (columns :data:`RECORDINGS_INDEX_COLUMNS`, then any more, as in the first
    row) joined on :data:`EPISODE_KEYS` with the matching rows of ``episodes``, whose values win for the columns
    it has; collisions, then failures first."""
    index = pd.DataFrame(rows, columns=list(rows[0]) if rows else list(RECORDINGS_INDEX_COLUMNS))
    if episodes is not None and len(episodes) and len(index):
        keys = [k for k in EPISODE_KEYS if k in episodes.columns]
        # The episodes table is authoritative for what it has (its ``outcome`` is the same word).
        extra = [c for c in episodes.columns if c not in keys and c not in ("file", "bytes")]
        if keys and extra:
            index = index.drop(columns=[c for c in extra if c in index.columns])
            ep = episodes[keys + extra].copy()
            for k in keys:
                ep[k] = ep[k].astype(index[k].dtype)
            if ep.duplicated(keys).any():
                raise ValueError(f"episodes table has duplicate rows for keys {keys}")
            index = index.merge(ep, on=keys, how="left", validate="one_to_one")
    if len(index):
        index["_fail"] = index["outcome"] != "success"
        index["collided"] = index["collided"].astype(bool)
        index = index.sort_values(["collided", "_fail", "contact_events", "method", "dataset", "seed", "scene",
                                   "ped_id"], ascending=[False, False, False, True, True, True, True, True],
                                  kind="stable").drop(columns="_fail").reset_index(drop=True)
    return index


@dataclass(frozen=True)
class RecordingsFolder:
    """Rerun recordings of one method on one dataset: ``*.rrd`` and ``index.parquet`` (column ``file``; the rest:
    :data:`RECORDINGS_INDEX_COLUMNS`, :func:`build_recordings_index`)."""

    path: Path

    @property
    def index_path(self) -> Path:
        return Path(self.path) / RECORDINGS_INDEX

    def write_index(self, index: pd.DataFrame) -> None:
        """``index.parquet`` (a :func:`build_recordings_index`), atomically."""
        with atomic_path(self.index_path) as p:
            index.to_parquet(p, index=False)
        write_digest(self.index_path)       # index.parquet.sha256, checked where it is read

    def read_index(self) -> pd.DataFrame | None:
        """The index with ``path`` (each recording's file) added, or None where there is no index."""
        path = self.index_path
        if not path.is_file():
            return None
        verify_digest(path, evaluate_stage_of(self.path))
        try:
            idx = pd.read_parquet(path)
        except Exception as e:  # pyarrow raises several types for a corrupt file
            raise InputError(f"{path}: cannot read recordings index: {e}") from None
        if "file" not in idx.columns:
            raise InputError(f"{path}: expected a 'file' column, got {list(idx.columns)}")
        for row, name in enumerate(idx["file"]):   # a file of this folder, never a path out of it (/etc/hostname)
            if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*\.rrd", name) or ".." in name:
                raise InputError(f"{path}: row {row}: file {str(name)[:120]!r}: expected the name of an .rrd file in "
                                 f"{self.path} (letters, digits, '_', '.', '-'), not a path")
        idx = idx.copy()
        idx["path"] = [Path(self.path) / f for f in idx["file"]]
        return idx


def recordings_folder(recordings_root: str | Path, method: str, dataset: str) -> RecordingsFolder:
    """``<recordings>/<method>/<dataset>``."""
    return RecordingsFolder(Path(recordings_root) / method / dataset)


SCENE_LAYERS = "scenes"   # <recordings>/scenes/<dataset>/<scene>.rrd: the crowd, once per scene (not a method)


def scene_layers_folder(recordings_root: str | Path, dataset: str) -> Path:
    """``<recordings>/scenes/<dataset>``: the scene layer ``<scene>.rrd`` of every scene of the dataset."""
    return Path(recordings_root) / SCENE_LAYERS / dataset


def scene_layer_path(recordings_root: str | Path, dataset: str, scene: str) -> Path:
    """``<recordings>/scenes/<dataset>/<scene>.rrd``."""
    return scene_layers_folder(recordings_root, dataset) / f"{scene}.rrd"
