"""The scene layer: one .rrd per scene with the replayed crowd, shared by every episode of the scene.

The pedestrians are the same for every method, seed and episode of a scene, so they are written
once, here, and the episode files (:mod:`socialnav.viz.episode`) hold only what is specific to
each episode. The file shares the episodes' application and recording id
(:func:`socialnav.viz.layout.scene_recording_id`): opened together, Rerun pools them into one
recording. It carries no blueprint: rerun 0.41 lays a pooled recording out with the default
blueprint of the file it registers first, so the small layout file of ``socialnav view``, given
first, must be the only one with a blueprint (:mod:`socialnav.viz.view`).

Each pedestrian is its own entity (``world/crowd/<id>``: so a view can grey out the one an agent
replaces), drawn at every frame from its first to its last, cleared on the frame after; positions
and 0.5 s velocity arrows are rounded to :data:`POSITION_QUANTUM` (display only).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr

from socialnav.config import EnvConfig
from socialnav.data.scene import Scene
from socialnav.io import atomic_dir, atomic_path
from socialnav.viz import rrd
from socialnav.viz.layout import (
    BOUNDS_COLOUR,
    PEDESTRIAN_COLOUR,
    TIMELINE,
    crowd_path,
    scene_recording_id,
)

POSITION_QUANTUM = 1.0 / 64.0     # m: crowd positions and arrows are rounded to this for display
ARROW_SECONDS = 0.5               # velocity arrows show where a pedestrian is 0.5 s later


def _quantise(x: np.ndarray, quantum: float = POSITION_QUANTUM) -> np.ndarray:
    return (np.round(np.asarray(x, np.float64) / quantum) * quantum).astype(np.float32)


def scene_layer_name(scene: str) -> str:
    return f"{scene}.rrd"


def log_bounds(rec: rrd.StableRecording, scene: Scene) -> None:
    xmin, ymin, xmax, ymax = scene.bounds
    rec.log_static("world/bounds", rr.Boxes2D(mins=[xmin, ymin], sizes=[xmax - xmin, ymax - ymin],
                                              colors=[BOUNDS_COLOUR], labels=[scene.name]))


def log_crowd(rec: rrd.StableRecording, scene: Scene, ped_radius: float) -> None:
    """Every pedestrian: static style and label, then its disc and velocity arrow on each frame it is present,
    and an empty row on the frame after its last (latest-at would hold it on screen otherwise)."""
    for c, ped in enumerate(scene.ped_ids):
        path = crowd_path(int(ped))
        rec.log_static(path, rr.Points2D.from_fields(radii=[ped_radius], colors=[PEDESTRIAN_COLOUR],
                                                     labels=[str(int(ped))], show_labels=True),
                       rr.Arrows2D.from_fields(radii=[0.015], colors=[PEDESTRIAN_COLOUR]))
        first, last = int(scene.first[c]), int(scene.last[c])
        pos = _quantise(scene.positions[first:last + 1, c])
        vec = _quantise(scene.velocities[first:last + 1, c] * ARROW_SECONDS)
        # One extra row, empty: the pedestrian leaves the screen.
        lengths = np.ones(pos.shape[0] + 1, np.int64)
        lengths[-1] = 0
        frames = np.arange(first, last + 2, dtype=np.int64)
        rec.send_columns(path, [rr.TimeColumn(TIMELINE, sequence=frames)],
                         [*rr.Points2D.columns(positions=pos).partition(lengths),
                          *rr.Arrows2D.columns(origins=pos, vectors=vec).partition(lengths)], strict=True)


def write_scene_layer(path: Path, scene: Scene, env: EnvConfig) -> int:
    """Write the scene layer of ``scene`` (atomically; the same scene gives the same bytes). Returns its size.

    ``env``: the ``env`` params section (the pedestrian radius).
    """
    path = Path(path)
    key = scene_layer_name(scene.name)       # the ids of its chunks (socialnav.viz.rrd)
    rec = rrd.stream(scene_recording_id(scene.name))
    try:
        sink = rr.binary_stream(rec)   # = rec.binary_stream(), which mypy cannot bind
        out = rrd.StableRecording(rec, key)
        out.send_recording_name(scene.name)
        log_bounds(out, scene)
        log_crowd(out, scene, env.ped_radius)
        data = sink.read(flush=True)
    finally:
        rec.disconnect()
    if not data:
        raise RuntimeError(f"{path}: the recording stream returned no data")
    data = rrd.canonical(data, key)
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return len(data)


def write_scene_layers(out_dir: Path, scenes: list[Scene], env: EnvConfig) -> dict[str, int]:
    """``out_dir/<scene>.rrd`` for every scene (the folder replaced as a whole); returns ``{file name: bytes}``."""
    with atomic_dir(out_dir) as tmp:
        return {scene_layer_name(s.name): write_scene_layer(tmp / scene_layer_name(s.name), s, env) for s in scenes}
