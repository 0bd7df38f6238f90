"""Hand-built scenes for tests, examples and sanity checks (no files involved)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from socialnav.config import DataConfig
from socialnav.data.scene import Scene, finite_difference_velocity

FPS = DataConfig.model_fields["fps"].default   # hand-built scenes run at the scenes' frame rate (data.fps)


def scene_from_tracks(
    tracks: Sequence[np.ndarray],
    starts: Sequence[int] | None = None,
    *,
    name: str = "synthetic",
    fps: float = FPS,
    ped_ids: Sequence[int] | None = None,
) -> Scene:
    """A Scene from per-pedestrian position tracks.

    Args:
        tracks: one ``[n_i, 2]`` array of positions (m) per pedestrian, one row per frame.
        starts: first frame of each track (default 0 for all).
        ped_ids: ids (default 1..P).
    Velocities are finite differences (docs/method.md §1).
    """
    starts = [0] * len(tracks) if starts is None else list(starts)
    if len(starts) != len(tracks):
        raise ValueError("one start frame per track expected")
    T = max(s + len(tr) for s, tr in zip(starts, tracks))
    P = len(tracks)
    pos = np.zeros((T, P, 2), np.float32)
    present = np.zeros((T, P), bool)
    for j, (s, tr) in enumerate(zip(starts, tracks)):  # construction only, not a hot path
        tr = np.asarray(tr, np.float32).reshape(-1, 2)
        pos[s:s + len(tr), j] = tr
        present[s:s + len(tr), j] = True
    vel = finite_difference_velocity(pos, present, fps)
    ids = np.arange(1, P + 1) if ped_ids is None else np.asarray(ped_ids)
    return Scene(name=name, fps=fps, frame0=0, ped_ids=ids.astype(np.int64), positions=pos, velocities=vel,
                 present=present)


def straight_track(start: Sequence[float], velocity: Sequence[float], n_frames: int, fps: float = FPS) -> np.ndarray:
    """``[n_frames, 2]`` positions of constant-velocity motion (m, m/s)."""
    t = np.arange(n_frames)[:, None] / fps
    return np.asarray(start, np.float64)[None, :] + t * np.asarray(velocity, np.float64)[None, :]
