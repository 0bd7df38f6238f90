"""Registered scenes (``data.scenes``) from raw file to Scene, whatever the format.

:func:`parse_registered` reads one fetched raw file with the parser of its registry entry
(``vsp``: UCY splines in pixels; ``social_gan`` / ``obsmat``: frame-indexed metres), checks its
sha256 against the pin (when there is one) before parsing, and returns the Scene with the
provenance that `parse` writes into ``<scene>.json``: format, file, digest and whether it was
pinned, the annotation rate (measured) and how the rows were resampled to ``data.fps``, and what
messy data was found: pedestrians dropped (too few rows or control points), tracks split at gaps
longer than ``data.max_gap_s``, steps faster than ``data.max_speed`` (reported, with a warning).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from socialnav.config import DataConfig, SceneSource
from socialnav.data.scene import Scene
from socialnav.data.text_formats import OBSMAT, SOCIAL_GAN, TextScene, load_text_scene
from socialnav.data.vsp import VSP_VIDEO_FPS, VspScene, load_vsp_scene
from socialnav.errors import InputError
from socialnav.io import sha256_file

MAX_LISTED = 20     # fast pedestrians listed in <scene>.json (all are counted)


@dataclass(frozen=True)
class ParsedScene:
    """A parsed registered scene: the Scene, its provenance for ``<scene>.json`` and a one-line summary."""

    scene: Scene
    provenance: dict
    summary: str
    warnings: list[str] = field(default_factory=list)   # lines for stderr (implausibly fast motion)


def file_sha256(path: Path) -> str:
    try:
        return sha256_file(path)
    except FileNotFoundError:
        raise InputError(f"{path}: raw file not found (run `socialnav fetch`)") from None


def parse_registered(name: str, source: SceneSource, path: str | Path, cfg: DataConfig) -> ParsedScene:
    """Read ``path`` (the fetched raw file of scene ``name``) as its registry entry says."""
    path = Path(path)
    digest = file_sha256(path)
    if source.sha256 is not None and digest != source.sha256:
        raise InputError(f"{path}: sha256 mismatch for scene {name}: expected {source.sha256} (data.scenes.{name}."
                         f"sha256), got {digest} (a different or damaged file; run `socialnav fetch` again)")
    common = {"format": source.format, "source_file": path.name, "registered_file": source.file,
              "url": source.url, "sha256": digest, "pinned": source.sha256 is not None,
              "interpolation": cfg.interpolation, "resampled_fps": cfg.fps}
    parsed: VspScene | TextScene
    if source.format == "vsp":
        parsed = load_vsp_scene(path, name, cfg, pixel_to_metre=source.metres)   # the pin is checked above
        provenance = {**common, "video_fps": VSP_VIDEO_FPS, "annotation": "splines (control points)",
                      "min_control_points": cfg.min_control_points,
                      "pixel_to_metre": source.metres.model_dump(), "n_splines": parsed.n_splines,
                      "n_dropped": len(parsed.dropped), "dropped": parsed.dropped}
        note = f"{len(parsed.dropped)} of {parsed.n_splines} splines dropped"
    else:
        fmt = SOCIAL_GAN if source.format == "social_gan" else OBSMAT
        parsed = load_text_scene(path, name, fmt=fmt, video_fps=source.video_fps, fps=cfg.fps,
                                 method=cfg.interpolation, frame_step=source.frame_step,
                                 min_rows=cfg.min_track_rows, max_gap_s=cfg.max_gap_s, max_speed=cfg.max_speed)
        dt = parsed.annotation_dt
        provenance = {**common, "video_fps": source.video_fps, "frame_step": parsed.frame_step,
                      "frame_step_stated": source.frame_step, "annotation_dt_s": dt,
                      "annotation_hz": 1.0 / dt, "min_track_rows": cfg.min_track_rows,
                      "n_dropped": len(parsed.dropped), "dropped": parsed.dropped}
        note = f"{len(parsed.dropped)} dropped, annotated at {1.0 / dt:g} Hz"
    # Messy data, counted: tracks cut at long gaps (new pedestrians), implausibly fast steps (reported only).
    provenance.update({"max_gap_s": cfg.max_gap_s, "n_split": len(parsed.splits), "split": parsed.splits,
                       "max_speed_mps": cfg.max_speed, "n_fast": len(parsed.fast), "fast": parsed.fast[:MAX_LISTED],
                       "fastest_mps": parsed.fastest_mps})
    if parsed.splits:
        note += f", {len(parsed.splits)} track(s) split at gaps > {cfg.max_gap_s:g} s"
    warnings = []
    if parsed.fast:
        top = max(parsed.fast, key=lambda d: d["speed_mps"])
        where = f"{path}:{top['line']}" if top["line"] is not None else str(path)
        warnings.append(f"{where}: scene {name}: {len(parsed.fast)} pedestrian(s) move faster than data.max_speed "
                        f"{cfg.max_speed:g} m/s between two samples (fastest: pedestrian {top['ped_id']}, "
                        f"{top['speed_mps']:.3g} m/s); kept, listed in {name}.json (a damaged or misread file?)")
        note += f", {len(parsed.fast)} implausibly fast"
    s = parsed.scene
    summary = (f"{name:<14} {source.format:<10} {s.n_peds:4d} peds ({note})  length "
               f"{s.lengths.min()}–{s.lengths.max()} frames  peak {s.peak_concurrency} on screen"
               + ("" if source.sha256 else f"  UNPINNED sha256 {digest[:16]}…"))
    return ParsedScene(scene=s, provenance=provenance, summary=summary, warnings=warnings)
