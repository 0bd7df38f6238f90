"""Evaluations: ``<eval>/<method>/<dataset>/`` (episodes, metrics), and the reactive crowd's ``crowd_<crowd>/``."""

from __future__ import annotations

import hashlib
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import pandas as pd
from pydantic import (
    BeforeValidator,
    StrictInt,
    StrictStr,
)

from socialnav.errors import InputError
from socialnav.io import (
    Staged,
    check_json_digest,
    read_bytes,
    with_json_digest,
)

if TYPE_CHECKING:  # pragma: no cover
    pass
from socialnav.artifacts.base import (
    EPISODES_DIGEST_KEY,
    EPISODES_FILE,
    METRIC_STATS,
    METRICS_FILE,
    expected,
    read_json,
    validate_json,
)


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
