"""Stage `parse`: raw UCY .vsp files → 25 fps scenes in metres (``<scene>.parquet`` + ``<scene>.json``).

Every scene is read, checksum-verified, parsed and validated before anything is written, so
a bad input file leaves no partial output. Each file is then written atomically.

Length conventions (both are in ``<scene>.json``):
- ``length_frames``: frames a pedestrian is present, ``last - first + 1`` (Scene.lengths);
- ``length_paper``: ``last - first - 1``, the convention of the paper's code
  (ranok92/deepirl samples ``np.arange(first, last)`` and counts the steps between the
  samples). It reproduces the paper's numbers (students003: 430 pedestrians, 53–2875,
  mean 406), so it is the one printed in the summary.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from tqdm import tqdm

from socialnav.artifacts import ScenesFolder
from socialnav.config import UCY_SCENES, Params
from socialnav.data.fetch import pinned_sha256, vsp_name
from socialnav.data.scene import Scene
from socialnav.data.vsp import VSP_VIDEO_FPS, VspScene, load_vsp_scene
from socialnav.errors import InputError

LENGTH_CONVENTION = ("length_frames = last - first + 1 (frames present); "
                     "length_paper = last - first - 1 (ranok92/deepirl: samples np.arange(first, last), "
                     "steps between them; reproduces the paper's 53-2875, mean 406 for students003)")


def paper_lengths(scene: Scene) -> np.ndarray:
    """``[P]`` lengths in the paper's convention, ``last - first - 1``."""
    return scene.last - scene.first - 1


def _stats(values: np.ndarray) -> dict:
    return {"min": int(values.min()), "max": int(values.max()), "mean": float(values.mean())}


def scene_metadata(parsed: VspScene, params: Params) -> dict:
    """``<scene>.json``: Scene.metadata plus provenance and the parse settings."""
    cfg = params.data
    return parsed.scene.metadata(
        length_paper=_stats(paper_lengths(parsed.scene)),
        length_convention=LENGTH_CONVENTION,
        source_file=parsed.source.name,
        sha256=parsed.sha256,
        video_fps=VSP_VIDEO_FPS,
        interpolation=cfg.interpolation,
        min_control_points=cfg.min_control_points,
        pixel_to_metre=cfg.pixel_to_metre.model_dump(),
        n_splines=parsed.n_splines,
        n_dropped=len(parsed.dropped),
        dropped=parsed.dropped,
    )


def summary_line(parsed: VspScene) -> str:
    s = parsed.scene
    paper = paper_lengths(s)
    return (f"{s.name:<14} {s.n_peds:4d} peds ({len(parsed.dropped)} of {parsed.n_splines} splines dropped)  "
            f"length {paper.min()}–{paper.max()} mean {paper.mean():.1f} (last−first−1; "
            f"{s.lengths.min()}–{s.lengths.max()} frames present)  peak {s.peak_concurrency} on screen")


def run(params: Params, raw: Path, out: Path, only: list[str] | None = None) -> dict[str, VspScene]:
    """Parse ``params.data.scenes`` (or ``only``) from ``raw/<scene>.vsp`` into ``out``."""
    scenes = list(only) if only else list(params.data.scenes)
    unknown = [s for s in scenes if s not in UCY_SCENES]
    if unknown:
        raise InputError(f"unknown scene(s) {unknown}; expected some of {list(UCY_SCENES)}")
    raw, out = Path(raw), Path(out)
    parsed: dict[str, VspScene] = {}
    # Phase 1: read, verify and validate everything; nothing is written yet.
    for scene in tqdm(scenes, desc="parse", unit="scene"):
        parsed[scene] = load_vsp_scene(raw / vsp_name(scene), scene, params.data, sha256=pinned_sha256(scene))
    # Phase 2: write, each file atomically.
    folder = ScenesFolder(out)
    for p in parsed.values():
        folder.save(p.scene, scene_metadata(p, params))
    for p in parsed.values():
        print(summary_line(p))
    return parsed
