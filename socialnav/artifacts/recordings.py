"""Recordings: ``<recordings>/<method>/<dataset>/`` (``index.parquet``, an ``.rrd`` per episode), the scene layers."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from socialnav.errors import InputError
from socialnav.io import (
    atomic_path,
    verify_digest,
    write_digest,
)

if TYPE_CHECKING:  # pragma: no cover
    pass
from socialnav.artifacts.base import RECORDINGS_INDEX
from socialnav.artifacts.evaluation import evaluate_stage_of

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
