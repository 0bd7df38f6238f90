"""Resample sparse pedestrian tracks to a fixed frame rate and assemble a Scene.

Shared by the .vsp parser (spline control points at 25 fps video frames) and the text
parsers (Social-GAN ``frame ped x y``, ETH ``obsmat.txt``). Both give, per pedestrian,
positions in metres at increasing video frame indices; docs/method.md §1 asks for positions at
every frame of the environment's rate with an interpolant that cannot overshoot:

- ``linear``: ``np.interp`` (reproduces the Social-GAN metre files);
- ``pchip``: ``scipy.interpolate.PchipInterpolator``, monotone between neighbouring
  samples, so each coordinate stays inside the range of the two samples around it.

An interpolating cubic spline is deliberately not offered (it overshoots by metres where
control points are far apart in time, docs/data.md §2a).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from socialnav.data.scene import MAX_DENSE_CELLS, Scene, finite_difference_velocity
from socialnav.errors import InputError

Interpolation = Literal["linear", "pchip"]
INTERPOLATIONS: tuple[str, ...] = ("linear", "pchip")

# Tolerance when mapping sample times to target frames (frames are exact integers, ratios of
# frame rates are not always exact in binary floating point).
_FRAME_EPS = 1e-9


@dataclass(frozen=True)
class Track:
    """One pedestrian's samples before resampling.

    Attributes:
        ped_id: pedestrian id (for .vsp: 1-based spline position in the file).
        frames: ``[K]`` float64 video frame indices, strictly increasing.
        xy: ``[K, 2]`` float64 positions, metres.
        lines: ``[K]`` int64 line of each sample in its file (for messages), or None.
    """

    ped_id: int
    frames: np.ndarray
    xy: np.ndarray
    lines: np.ndarray | None = None

    def __post_init__(self) -> None:
        k = self.frames.shape[0]
        if self.frames.shape != (k,) or self.xy.shape != (k, 2):
            raise ValueError(f"track {self.ped_id}: frames must be [K] and xy [K, 2], "
                             f"got {self.frames.shape} / {self.xy.shape}")
        if self.lines is not None and self.lines.shape != (k,):
            raise ValueError(f"track {self.ped_id}: lines must be [{k}], got {self.lines.shape}")
        if k == 0 or np.any(np.diff(self.frames) <= 0):
            raise ValueError(f"track {self.ped_id}: frames must be non-empty and strictly increasing")

    @property
    def n_samples(self) -> int:
        return int(self.frames.size)

    def line(self, i: int = 0) -> int | None:
        """The file line of sample ``i`` (None when unknown)."""
        return None if self.lines is None else int(self.lines[i])

    def piece(self, lo: int, hi: int, ped_id: int) -> Track:
        """Samples ``lo:hi`` as a track of pedestrian ``ped_id``."""
        return Track(ped_id=ped_id, frames=self.frames[lo:hi], xy=self.xy[lo:hi],
                     lines=None if self.lines is None else self.lines[lo:hi])


def split_at_gaps(tracks: list[Track], max_gap: float, next_id: int) -> tuple[list[Track], list[dict]]:
    """Every track cut where two consecutive samples are more than ``max_gap`` video frames apart.

    Someone who leaves the picture and comes back (or an id a tracker reuses) would otherwise be
    interpolated across the gap as if they had walked. The first piece keeps the pedestrian's id;
    each later piece becomes a new pedestrian, ids ``next_id, next_id + 1, ...`` in track order.
    Returns the tracks and one ``{"ped_id", "new_ped_id", "line", "gap_frames"}`` per cut (``line``:
    the first sample after the gap).
    """
    out: list[Track] = []
    splits: list[dict] = []
    for tr in tracks:
        cuts = np.flatnonzero(np.diff(tr.frames) > max_gap) + 1
        if cuts.size == 0:
            out.append(tr)
            continue
        bounds = [0, *cuts.tolist(), tr.n_samples]
        for k, (lo, hi) in enumerate(zip(bounds[:-1], bounds[1:])):
            pid = tr.ped_id if k == 0 else next_id
            if k:
                next_id += 1
                splits.append({"ped_id": tr.ped_id, "new_ped_id": pid, "line": tr.line(lo),
                               "gap_frames": float(tr.frames[lo] - tr.frames[lo - 1])})
            out.append(tr.piece(lo, hi, pid))
    return out, splits


def fast_motion(tracks: list[Track], video_fps: float, max_speed: float) -> list[dict]:
    """``{"ped_id", "speed_mps", "line"}`` of every track with a step between consecutive samples faster than
    ``max_speed`` m/s (its fastest step; ``line``: the sample it arrives at), by pedestrian."""
    out = []
    for tr in tracks:
        if tr.n_samples < 2:
            continue
        speed = np.hypot(*np.diff(tr.xy, axis=0).T) / (np.diff(tr.frames) / video_fps)
        i = int(np.argmax(speed))
        if speed[i] > max_speed:
            out.append({"ped_id": tr.ped_id, "speed_mps": float(speed[i]), "line": tr.line(i + 1)})
    return out


def fastest(tracks: list[Track], video_fps: float) -> float:
    """The fastest step between consecutive samples of any track, m/s (0 without any step)."""
    steps = [np.hypot(*np.diff(tr.xy, axis=0).T) / (np.diff(tr.frames) / video_fps) for tr in tracks
             if tr.n_samples >= 2]
    return float(max((s.max() for s in steps), default=0.0))


def target_frames(first: float, last: float, video_fps: float, fps: float) -> np.ndarray:
    """Frames (at ``fps``) whose time lies in ``[first, last]`` video frames (at ``video_fps``).

    Returns ``[n]`` int64 absolute frame numbers at the target rate; with equal rates these are
    simply ``first, first + 1, ..., last``.
    """
    ratio = fps / video_fps
    k0 = int(np.ceil(first * ratio - _FRAME_EPS))
    k1 = int(np.floor(last * ratio + _FRAME_EPS))
    return np.arange(k0, k1 + 1, dtype=np.int64)


def interpolate(frames: np.ndarray, xy: np.ndarray, at: np.ndarray, method: Interpolation) -> np.ndarray:
    """Positions ``[len(at), 2]`` at video frames ``at`` (inside ``[frames[0], frames[-1]]``).

    ``frames`` ``[K]`` strictly increasing, ``xy`` ``[K, 2]``. A single sample is returned as is.
    """
    if frames.size == 1:
        return np.repeat(xy, at.size, axis=0)
    if method == "linear":
        return np.stack([np.interp(at, frames, xy[:, 0]), np.interp(at, frames, xy[:, 1])], axis=1)
    if method == "pchip":
        from scipy.interpolate import PchipInterpolator  # imported here: scipy is slow to import

        return PchipInterpolator(frames, xy, axis=0, extrapolate=False)(at)
    raise ValueError(f"unknown interpolation {method!r}; expected one of {list(INTERPOLATIONS)}")


def resample_tracks(
    name: str,
    tracks: list[Track],
    *,
    video_fps: float,
    fps: float,
    method: Interpolation = "linear",
    source: str | Path | None = None,
) -> tuple[Scene, list[dict]]:
    """Interpolate every track to every frame at ``fps`` inside its span and build a Scene.

    Args:
        name: scene name.
        tracks: pedestrians, each with samples at video frames (rate ``video_fps``).
        video_fps: frames per second of the frame indices in the tracks.
        fps: frames per second of the returned Scene (the environment's 25).
        method: ``linear`` or ``pchip``.
        source: the file the tracks come from, to name it in errors.

    Raises InputError (naming ``source``) when the scene's dense ``[frames, pedestrians]`` grid
    would exceed :data:`~socialnav.data.scene.MAX_DENSE_CELLS`, or no pedestrian is left.

    Returns:
        The Scene (positions m, velocities m/s by finite differences, docs/method.md §1) and the
        list of tracks left out because no target frame falls inside their span
        (``{"ped_id", "reason"}``; impossible when ``fps >= video_fps``).
    """
    if method not in INTERPOLATIONS:
        raise ValueError(f"unknown interpolation {method!r}; expected one of {list(INTERPOLATIONS)}")
    where = f"{source}: scene {name}" if source is not None else f"scene {name}"
    if tracks:   # checked before any sample is made: frames far apart must fail, not allocate without bound
        ratio = fps / video_fps
        first = min(float(tr.frames[0]) for tr in tracks) * ratio
        last = max(float(tr.frames[-1]) for tr in tracks) * ratio
        cells = (last - first + 1) * len(tracks)
        if cells > MAX_DENSE_CELLS:
            raise InputError(f"{where}: frames {first:.0f}..{last:.0f} (at {fps:g} fps) x {len(tracks)} pedestrians "
                             f"is {cells:.3g} dense cells, more than {MAX_DENSE_CELLS:.0e}; expected a scene "
                             "of at most a few hours (a damaged frame number?)")
    kept: list[tuple[int, np.ndarray, np.ndarray]] = []
    dropped: list[dict] = []
    for tr in tracks:
        out_frames = target_frames(tr.frames[0], tr.frames[-1], video_fps, fps)
        if out_frames.size == 0:
            dropped.append({"ped_id": tr.ped_id,
                            "reason": f"no {fps:g} fps frame inside its span {tr.frames[0]:g}-{tr.frames[-1]:g}"})
            continue
        at = np.clip(out_frames * (video_fps / fps), tr.frames[0], tr.frames[-1])
        kept.append((tr.ped_id, out_frames, interpolate(tr.frames, tr.xy, at, method)))
    if not kept:
        raise InputError(f"{where}: no pedestrian left to resample")
    frame0 = min(int(f[0]) for _, f, _ in kept)
    n_frames = max(int(f[-1]) for _, f, _ in kept) - frame0 + 1
    n_peds = len(kept)
    pos = np.zeros((n_frames, n_peds, 2), np.float64)
    present = np.zeros((n_frames, n_peds), bool)
    for col, (_, f, xy) in enumerate(kept):
        pos[f - frame0, col] = xy
        present[f - frame0, col] = True
    vel = finite_difference_velocity(pos, present, fps)
    scene = Scene(name=name, fps=float(fps), frame0=frame0,
                  ped_ids=np.array([pid for pid, _, _ in kept], np.int64),
                  positions=pos.astype(np.float32), velocities=vel.astype(np.float32), present=present)
    return scene, dropped
