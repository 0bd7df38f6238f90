"""Parsed scenes and expert features: ``<scenes>/``, ``<features>/<feature_set>/``."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from socialnav.errors import InputError
from socialnav.io import (
    atomic_path,
    sha256_file,
    write_json,
)

if TYPE_CHECKING:  # pragma: no cover
    from socialnav.data.scene import Scene
from socialnav.artifacts.base import read_json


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
