"""Stage `parse`: every registered scene's raw file → a scene at data.fps in metres (``<scene>.parquet`` + ``.json``).

Each entry of ``data.scenes`` is read with the parser of its format (``socialnav.data.sources``):
``vsp`` splines in pixels, or frame-indexed ``social_gan`` / ``obsmat`` rows in metres, resampled
to ``data.fps`` (``data.interpolation``). Every scene is read, checksum-verified, parsed and
validated before anything is written, so a bad input file leaves no partial output. Each file is
then written atomically.

Length conventions (both are in ``<scene>.json``):
- ``length_frames``: frames a pedestrian is present, ``last - first + 1`` (Scene.lengths);
- ``length_paper``: ``last - first - 1``, the convention of the paper's code
  (ranok92/deepirl samples ``np.arange(first, last)`` and counts the steps between the
  samples). It reproduces the paper's numbers (students003: 430 pedestrians, 53–2875,
  mean 406), so it is the one printed in the summary.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

from socialnav.artifacts import ScenesFolder
from socialnav.config import Params
from socialnav.data.fetch import raw_name
from socialnav.data.scene import Scene
from socialnav.data.sources import ParsedScene, parse_registered
from socialnav.errors import InputError, shown
from socialnav.io import ensure_writable_dir

LENGTH_CONVENTION = ("length_frames = last - first + 1 (frames present); "
                     "length_paper = last - first - 1 (ranok92/deepirl: samples np.arange(first, last), "
                     "steps between them; reproduces the paper's 53-2875, mean 406 for students003)")


def paper_lengths(scene: Scene) -> np.ndarray:
    """``[P]`` lengths in the paper's convention, ``last - first - 1``."""
    return scene.last - scene.first - 1


def _stats(values: np.ndarray) -> dict:
    return {"min": int(values.min()), "max": int(values.max()), "mean": float(values.mean())}


def scene_metadata(parsed: ParsedScene) -> dict:
    """``<scene>.json``: Scene.metadata plus provenance and the parse settings."""
    return parsed.scene.metadata(
        length_paper=_stats(paper_lengths(parsed.scene)),
        length_convention=LENGTH_CONVENTION,
        **parsed.provenance,
    )


def run(params: Params, raw: Path, out: Path, only: list[str] | None = None) -> dict[str, ParsedScene]:
    """Parse the registered scenes (``params.data.scenes``, or ``only`` of them) from ``raw`` into ``out``."""
    registry = params.data.scenes
    names = list(only) if only else list(registry)
    unknown = [s for s in names if s not in registry]
    if unknown:
        raise InputError(f"scene(s) {shown(unknown)} not registered in data.scenes (registered: "
                         f"{shown(list(registry))})")
    raw, out = Path(raw), Path(out)
    parsed: dict[str, ParsedScene] = {}
    # Phase 1: read, verify and validate everything; nothing is written yet.
    for name in tqdm(names, desc="parse", unit="scene"):
        src = registry[name]
        parsed[name] = parse_registered(name, src, raw / raw_name(name, src), params.data)
    # Phase 2: write, each file atomically.
    folder = ScenesFolder(ensure_writable_dir(out, "the parsed scenes"))
    for p in parsed.values():
        folder.save(p.scene, scene_metadata(p))
    for p in parsed.values():
        paper = paper_lengths(p.scene)
        print(f"{p.summary}  (paper convention last−first−1: {paper.min()}–{paper.max()} mean {paper.mean():.1f})")
        for line in p.warnings:
            print(f"warning: {line}", file=sys.stderr)
    return parsed
