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


def head_on_pairs(angles: Sequence[float], *, sidestep: float, speed: float = 1.2, half: float = 3.6,
                  centre: Sequence[float] = (6.0, 6.0), gap: int = 400, fps: float = FPS) -> Scene:
    """Pairs of pedestrians meeting head-on, one pair at a time (``gap`` frames apart, never two on screen).

    In pair j (direction ``angles[j]``, radians) pedestrian 2j walks 2·``half`` m from ``centre − half·u`` to
    ``centre + half·u`` at ``speed`` (m/s) while pedestrian 2j + 1 walks the same line the other way, so the two
    meet at ``centre`` halfway. With ``sidestep`` s ≠ 0 the first steps aside and back: its offset to the right of
    its line is s·sin²(π·w), w rising from 0 to 1 over the 4 s around the meeting, so the two pass s apart; with 0
    it walks straight through the other (the demonstrations of ``tests/irl/test_known_answer_avoidance.py``).
    """
    n_frames = int(round(2 * half / speed * fps)) + 1
    t = np.arange(n_frames) / fps
    w = np.clip((t - (half / speed - 2.0)) / 4.0, 0.0, 1.0)
    right = -sidestep * np.sin(np.pi * w) ** 2                # offset along the left normal: negative is right
    c = np.asarray(centre, np.float64)
    tracks = []
    for a in angles:                                          # construction only, not a hot path
        u = np.array([np.cos(a), np.sin(a)])
        n = np.array([-u[1], u[0]])
        tracks.append(c + (speed * t - half)[:, None] * u + right[:, None] * n)
        tracks.append(c + (half - speed * t)[:, None] * u)
    starts = [gap * (j // 2) for j in range(len(tracks))]
    return scene_from_tracks(tracks, starts, name="head_on", fps=fps)
