"""Scene: one replayed pedestrian scene as dense arrays at the environment's frame rate.

Two views of the same data:
- per-pedestrian dense arrays ``positions``/``velocities`` ``[n_frames, n_peds, 2]`` with a
  ``present`` mask, used to read a replaced pedestrian's own ground truth;
- per-frame compact arrays ``frame_slots`` ``[n_frames, K]`` (pedestrian column or -1,
  K = peak concurrency), used by the environment to read every pedestrian on screen at
  a frame with one gather and no Python loop.

On disk a scene is a long parquet table (one row per pedestrian per frame:
``frame, ped_id, x, y, vx, vy``; metres, m/s) plus a JSON metadata file.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import mmap
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pandas as pd

COLUMNS = ("frame", "ped_id", "x", "y", "vx", "vy")
# Largest dense [frames, pedestrians] grid a parsed scene may have: ~1.5 GB and a few seconds to build
# (~75 bytes per cell with the per-frame views), 8x the largest UCY scene (students003, 2.3e6 cells).
# A damaged frame number must fail here, not allocate without bound.
MAX_DENSE_CELLS = 20_000_000


class SceneError(ValueError):
    """A scene file or table that does not have what a Scene needs."""


def _sparse_zeros(shape: tuple[int, ...], dtype: type) -> np.ndarray:
    """Zeros on anonymous memory: a page is allocated when first written, and never as a huge page.

    On Linux ``np.zeros`` asks for transparent huge pages on arrays of 4 MB and more, so one write commits 2 MB of
    zeros around it: the block-diagonal grids of a pooled scene (a benchmark fold's are ~1 GB each, a
    few percent of it present) would be committed almost whole.
    """
    nbytes = math.prod(shape) * np.dtype(dtype).itemsize
    if nbytes == 0:
        return np.zeros(shape, dtype)
    return np.frombuffer(mmap.mmap(-1, nbytes), dtype).reshape(shape)


@dataclass(frozen=True, eq=False)
class Scene:
    """Dense arrays of one scene. Frames are local indices 0..n_frames-1 (absolute = frame0 + i).

    Attributes:
        name: scene name (e.g. ``students003``).
        fps: frames per second (``data.fps`` of params.yaml; the environment's dt is 1 / fps).
        frame0: absolute frame number of local frame 0.
        ped_ids: ``[P]`` int64 pedestrian ids (1-based spline position for .vsp).
        positions: ``[T, P, 2]`` float32 metres, 0 where absent.
        velocities: ``[T, P, 2]`` float32 m/s, 0 where absent.
        present: ``[T, P]`` bool.
        first: ``[P]`` int64 first local frame of each pedestrian.
        last: ``[P]`` int64 last local frame (inclusive).
        bounds: ``(xmin, ymin, xmax, ymax)`` metres over all positions.
        step_max: ``[P]`` float64 largest distance a pedestrian moves from one frame to the next, m.
        frame_step_max: ``[T + 1, K]`` float32 the same per slot of ``frame_slots_padded`` (NaN: no one).
        by_first, by_last: ``[P]`` int64 columns in order of first / last frame (stable).
        span_cells: ``([N], [N])`` int64 frame and column of every present cell, pedestrian by pedestrian and each
            one's frames in order (the layout of :attr:`span_positions`).
    """

    name: str
    fps: float
    frame0: int
    ped_ids: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    present: np.ndarray
    first: np.ndarray = field(init=False)
    last: np.ndarray = field(init=False)
    frame_slots: np.ndarray = field(init=False)
    frame_pos: np.ndarray = field(init=False, repr=False)
    frame_vel: np.ndarray = field(init=False, repr=False)
    frame_slots_padded: np.ndarray = field(init=False, repr=False)
    step_max: np.ndarray = field(init=False, repr=False)
    frame_step_max: np.ndarray = field(init=False, repr=False)
    by_first: np.ndarray = field(init=False, repr=False)
    by_last: np.ndarray = field(init=False, repr=False)
    span_cells: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False)
    bounds: tuple[float, float, float, float] = field(init=False)

    def __post_init__(self) -> None:
        T, P = self.present.shape
        if self.positions.shape != (T, P, 2) or self.velocities.shape != (T, P, 2):
            raise SceneError(f"scene {self.name}: positions/velocities must be [{T}, {P}, 2], "
                             f"got {self.positions.shape} / {self.velocities.shape}")
        if self.ped_ids.shape != (P,):
            raise SceneError(f"scene {self.name}: ped_ids must be [{P}], got {self.ped_ids.shape}")
        if P == 0 or T == 0:
            raise SceneError(f"scene {self.name}: no pedestrians or no frames")
        # The present cells frame by frame, in column order (one scan of the grid; from here on only the present
        # cells are touched: a pooled benchmark scene is mostly empty), and pedestrian by pedestrian, each one's
        # frames in order (its span: a stable sort of the present cells by column).
        t, p = np.nonzero(self.present)
        by_col = np.argsort(p, kind="stable")
        span_t, span_p = t[by_col], p[by_col]
        per_ped = np.bincount(span_p, minlength=P)
        if not per_ped.all():
            raise SceneError(f"scene {self.name}: pedestrian(s) {self.ped_ids[per_ped == 0].tolist()} have no frames")
        offsets = np.cumsum(per_ped) - per_ped
        first, last = span_t[offsets].astype(np.int64), span_t[offsets + per_ped - 1].astype(np.int64)
        # Presence must be one contiguous span per pedestrian: as many frames as from its first to its last.
        if not np.array_equal(per_ped, last - first + 1):
            raise SceneError(f"scene {self.name}: a pedestrian's frames are not contiguous")
        object.__setattr__(self, "span_cells", (span_t, span_p))
        # Cell i is the rank[i]-th pedestrian on screen at frame t[i].
        counts = np.bincount(t, minlength=T)
        K = int(counts.max())
        rank = np.arange(t.size) - (np.cumsum(counts) - counts)[t]
        # frame_slots[t, k] = k-th present pedestrian column at frame t, -1 padding.
        slots = np.full((T, K), -1, np.int32)
        slots[t, rank] = p
        pts = self.positions[t, p]
        bounds = (float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max()))
        object.__setattr__(self, "first", first)
        object.__setattr__(self, "last", last)
        object.__setattr__(self, "frame_slots", slots)
        # Compact per-frame copies with one empty frame appended (index T: "after the scene"),
        # so the environment reads everyone on screen with one contiguous row gather.
        frame_pos = np.zeros((T + 1, K, 2), np.float32)
        frame_vel = np.zeros((T + 1, K, 2), np.float32)
        frame_pos[t, rank], frame_vel[t, rank] = pts, self.velocities[t, p]
        object.__setattr__(self, "frame_pos", frame_pos)
        object.__setattr__(self, "frame_vel", frame_vel)
        object.__setattr__(self, "frame_slots_padded", np.concatenate([slots, np.full((1, K), -1, np.int32)]))
        # What the environment's held frames need to skip pedestrians that cannot be touched in a decision
        # interval (socialnav.env.replay): each pedestrian's largest one-frame displacement (m, float64) and the
        # columns ordered by first and by last frame (those entering, or leaving, inside an interval are one
        # contiguous run of them). Read along each pedestrian's own span (span_positions): the step from one
        # pedestrian's last frame to the next one's first is no step, and a one-frame pedestrian has 0.
        step = np.diff(self.span_positions, axis=0)
        moved = np.append(np.hypot(step[:, 0], step[:, 1]), np.float32(0))
        moved[self._span_offsets[1:] - 1] = 0
        step_max = np.maximum.reduceat(moved, self._span_offsets)
        object.__setattr__(self, "step_max", step_max.astype(np.float64))
        object.__setattr__(self, "frame_step_max", np.where(self.frame_slots_padded >= 0,
                                                            step_max[self.frame_slots_padded], np.float32(np.nan)))
        object.__setattr__(self, "by_first", np.argsort(first, kind="stable"))
        object.__setattr__(self, "by_last", np.argsort(last, kind="stable"))
        object.__setattr__(self, "bounds", bounds)

    @cached_property
    def _span_offsets(self) -> np.ndarray:
        """``[P]`` int64: where each pedestrian's span starts in :attr:`span_positions`."""
        lengths = self.last - self.first + 1
        return np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)

    @cached_property
    def span_positions(self) -> np.ndarray:
        """``[N, 2]`` float32: every pedestrian's positions over its own span of frames, pedestrian by pedestrian
        (N = the present cells), so a pedestrian's consecutive frames are adjacent in memory (the environment reads
        a few pedestrians over a few frames at a time). Ragged, not ``[P, T]``: pooled scenes put their scenes
        back to back in time, where a dense copy would grow with pedestrians x frames (5 GB for a benchmark fold)."""
        t, p = self.span_cells
        return self.positions[t, p]

    @cached_property
    def span_velocities(self) -> np.ndarray:
        """``[N, 2]`` float32: ``velocities`` laid out as :attr:`span_positions`."""
        t, p = self.span_cells
        return self.velocities[t, p]

    @cached_property
    def first_sorted(self) -> np.ndarray:
        """``[P]`` int64: ``first[by_first]``, the first frames in order (who enters in a run of frames: one search)."""
        return self.first[self.by_first]

    @cached_property
    def last_sorted(self) -> np.ndarray:
        """``[P]`` int64: ``last[by_last]``, the last frames in order."""
        return self.last[self.by_last]

    @property
    def span_offsets(self) -> np.ndarray:
        """``[P]`` int64: where each pedestrian's span starts in :attr:`span_positions`."""
        return self._span_offsets

    @property
    def n_frames(self) -> int:
        return self.present.shape[0]

    @property
    def n_peds(self) -> int:
        return self.present.shape[1]

    @property
    def lengths(self) -> np.ndarray:
        """``[P]`` trajectory length in frames (last - first + 1)."""
        return self.last - self.first + 1

    @property
    def peak_concurrency(self) -> int:
        return self.frame_slots.shape[1]

    def goals(self, cols: np.ndarray) -> np.ndarray:
        """``[B, 2]`` float64: the final position of each pedestrian column (an episode's goal), m."""
        cols = np.asarray(cols)
        return self.positions[self.last[cols], cols].astype(np.float64)

    def mean_speeds(self, cols: np.ndarray) -> np.ndarray:
        """``[B]`` float64: each pedestrian's mean speed over its own track, path length / duration (m/s).

        The path length sums the distances between consecutive frames; a one-frame track has speed 0.
        """
        cols = np.asarray(cols)
        pos = self.positions[:, cols].astype(np.float64)                  # [T, B, 2], 0 where absent
        both = self.present[1:, cols] & self.present[:-1, cols]
        d = pos[1:] - pos[:-1]
        path = np.where(both, np.hypot(d[..., 0], d[..., 1]), 0.0).sum(axis=0)
        duration = (self.last[cols] - self.first[cols]) / self.fps
        return np.where(duration > 0, path / np.maximum(duration, 1e-12), 0.0)

    def column(self, ped_id: int) -> int:
        """Column of a pedestrian id; KeyError if absent."""
        hits = np.flatnonzero(self.ped_ids == ped_id)
        if hits.size == 0:
            raise KeyError(f"scene {self.name}: no pedestrian with id {ped_id}")
        return int(hits[0])

    @classmethod
    def concat(cls, scenes: list[Scene], name: str, gaps: list[int]) -> tuple[Scene, np.ndarray, np.ndarray]:
        """Several scenes as one, back to back in time: scene i's frames follow scene i − 1's and ``gaps[i - 1]``
        empty frames (so an episode that runs past its scene's end meets nobody of the next one).

        Pedestrians of different scenes never share a frame, so episodes of the pooled scene are
        exactly the episodes of the scenes it pools (their metric frames may differ). Only present cells are
        copied: the pooled grids are 0 wherever no pedestrian is (as :meth:`from_table` builds them). Returns the
        scene and, per input scene, the offset of its columns and of its pedestrian ids (ids are
        shifted to stay unique). Every scene must have the same fps.
        """
        if not scenes:
            raise SceneError("concat: no scenes")
        if len({s.fps for s in scenes}) != 1:
            raise SceneError(f"concat: scenes {[s.name for s in scenes]} have different fps {[s.fps for s in scenes]}")
        if len(gaps) != len(scenes) - 1 or any(g < 0 for g in gaps):
            raise SceneError(f"concat: expected {len(scenes) - 1} non-negative gaps, got {gaps}")
        T = sum(s.n_frames for s in scenes) + sum(gaps)
        P = sum(s.n_peds for s in scenes)
        # The grids are block diagonal (a scene's pedestrians in its own frames), mostly empty: only the present
        # cells are written, into zeros whose pages exist only once written (_sparse_zeros).
        pos = _sparse_zeros((T, P, 2), np.float32)
        vel = _sparse_zeros((T, P, 2), np.float32)
        present = _sparse_zeros((T, P), np.bool_)
        col_off = np.zeros(len(scenes), np.int64)
        id_off = np.zeros(len(scenes), np.int64)
        ids, t0, c0, next_id = [], 0, 0, 0
        for i, s in enumerate(scenes):
            col_off[i], id_off[i] = c0, next_id - int(s.ped_ids.min())
            t, p = s.span_cells
            cell = (t + t0, p + c0)
            pos[cell], vel[cell], present[cell] = s.span_positions, s.span_velocities, True
            ids.append(s.ped_ids + id_off[i])
            next_id = int(ids[-1].max()) + 1
            t0 += s.n_frames + (gaps[i] if i < len(gaps) else 0)
            c0 += s.n_peds
        pooled = cls(name=name, fps=scenes[0].fps, frame0=0, ped_ids=np.concatenate(ids), positions=pos,
                     velocities=vel, present=present)
        return pooled, col_off, id_off

    # ---------------------------------------------------------------- tables
    @classmethod
    def from_table(cls, name: str, table: pd.DataFrame, fps: float) -> Scene:
        """Build from a long table with columns ``frame, ped_id, x, y, vx, vy``."""
        missing = [c for c in COLUMNS if c not in table.columns]
        if missing:
            raise SceneError(f"scene {name}: table lacks column(s) {missing}; expected {list(COLUMNS)}")
        if table.empty:
            raise SceneError(f"scene {name}: empty table")
        try:
            frames = table["frame"].to_numpy(np.int64)
            ped = table["ped_id"].to_numpy(np.int64)
            with np.errstate(over="ignore"):   # float32 as stored: a damaged 1e300 becomes inf, rejected below
                xy = table[["x", "y"]].to_numpy(np.float32)
                vxy = table[["vx", "vy"]].to_numpy(np.float32)
        except (ValueError, TypeError) as e:
            raise SceneError(f"scene {name}: expected integer frame/ped_id and numeric x, y, vx, vy columns ({e})"
                             ) from None
        if not (np.isfinite(xy).all() and np.isfinite(vxy).all()):
            raise SceneError(f"scene {name}: expected finite positions and velocities, found NaN or inf")
        frame0 = int(frames.min())
        T = int(frames.max()) - frame0 + 1
        ped_ids, col = np.unique(ped, return_inverse=True)
        P = ped_ids.size
        if T * P > MAX_DENSE_CELLS:
            raise SceneError(f"scene {name}: frames {frame0}..{frame0 + T - 1} x {P} pedestrians is more than "
                             f"{MAX_DENSE_CELLS:.0e} dense cells; expected a scene of a few hours at most")
        t = frames - frame0
        if np.unique(t * P + col).size != len(table):
            raise SceneError(f"scene {name}: duplicate (frame, ped_id) rows")
        pos = np.zeros((T, P, 2), np.float32)
        vel = np.zeros((T, P, 2), np.float32)
        present = np.zeros((T, P), bool)
        pos[t, col] = xy
        vel[t, col] = vxy
        present[t, col] = True
        return cls(name=name, fps=fps, frame0=frame0, ped_ids=ped_ids, positions=pos,
                   velocities=vel, present=present)

    def to_table(self) -> pd.DataFrame:
        t, c = np.nonzero(self.present)
        order = np.lexsort((t, c))  # sorted by pedestrian, then frame
        t, c = t[order], c[order]
        return pd.DataFrame({
            "frame": (t + self.frame0).astype(np.int64),
            "ped_id": self.ped_ids[c].astype(np.int64),
            "x": self.positions[t, c, 0], "y": self.positions[t, c, 1],
            "vx": self.velocities[t, c, 0], "vy": self.velocities[t, c, 1],
        })

    def metadata(self, **extra: object) -> dict:
        lengths = self.lengths
        conc = self.present.sum(axis=1)
        return {
            "name": self.name, "fps": self.fps,
            "frame_range": [self.frame0, self.frame0 + self.n_frames - 1],
            "bounds": {"xmin": self.bounds[0], "ymin": self.bounds[1], "xmax": self.bounds[2], "ymax": self.bounds[3]},
            "n_pedestrians": self.n_peds,
            "length_frames": {"min": int(lengths.min()), "max": int(lengths.max()), "mean": float(lengths.mean())},
            "concurrency": {"peak": int(conc.max()), "mean": float(conc[conc > 0].mean())},
            "ped_frames": int(self.present.sum()),
            **extra,
        }

    @classmethod
    def load(cls, parquet: str | Path, fps: float | None = None) -> Scene:
        """Load ``<scene>.parquet`` and its frame rate from the ``<scene>.json`` beside it (both written by
        `socialnav parse`). SceneError naming the file for anything missing, unreadable or malformed.

        Nothing damaged or edited is used: the parquet's sha256 must be the one the json
        records (``parquet_sha256``, written with it), and the json's ``fps`` must be ``fps``
        (``data.fps`` of the params, when given).
        """
        parquet = Path(parquet)
        meta_path = parquet.with_suffix(".json")
        rerun = "rerun `socialnav parse`"
        if not parquet.exists():
            raise SceneError(f"{parquet}: scene file not found (run `socialnav parse`)")
        if not meta_path.exists():
            raise SceneError(f"{meta_path}: scene metadata not found (run `socialnav parse`); it holds the fps")
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8-sig"))   # a BOM (a hand edit) is dropped
        except (OSError, UnicodeDecodeError) as e:
            raise SceneError(f"{meta_path}: cannot read: {getattr(e, 'strerror', None) or e} ({rerun})") from None
        except (ValueError, RecursionError) as e:   # JSONDecodeError, an integer of > 4300 digits, deep nesting
            raise SceneError(f"{meta_path}: not valid JSON ({_one_line(e)}); expected the scene metadata ({rerun})"
                             ) from None
        if not isinstance(meta, dict) or "fps" not in meta:
            raise SceneError(f"{meta_path}: expected a key 'fps' (frames per second of the scene)")
        found = meta["fps"]
        if isinstance(found, bool) or not isinstance(found, (int, float)) or not math.isfinite(found) or found <= 0:
            raise SceneError(f"{meta_path}: key 'fps': expected a positive finite number (frames per second of "
                             f"the scene), got {found!r}")
        if fps is not None and float(found) != float(fps):
            raise SceneError(f"{meta_path}: key 'fps': {found!r}, but data.fps is {fps!r} (edited, or parsed with "
                             f"other params; {rerun})")
        digest = meta.get("parquet_sha256")
        if not isinstance(digest, str) or len(digest) != 64:
            raise SceneError(f"{meta_path}: key 'parquet_sha256': expected the sha256 of {parquet.name}, got "
                             f"{str(digest)[:80]!r} (written by an older socialnav? {rerun})")
        try:
            data = parquet.read_bytes()
            table = pd.read_parquet(io.BytesIO(data))
        except Exception as e:  # pyarrow raises several types (ArrowInvalid, OSError, ...) for a damaged file
            reason = _one_line(e).split(f"'{parquet}': ", 1)[-1]   # pyarrow repeats the path
            raise SceneError(f"{parquet}: cannot read the scene table ({type(e).__name__}: {reason}); "
                             f"expected a parquet table {list(COLUMNS)} ({rerun})") from None
        try:
            scene = cls.from_table(parquet.stem, table, float(found))
        except SceneError as e:
            raise SceneError(f"{parquet}: {e}") from None
        if hashlib.sha256(data).hexdigest() != digest:
            raise SceneError(f"{parquet}: sha256 differs from the one {meta_path.name} records (damaged or edited "
                             f"after `socialnav parse`; {rerun})")
        return scene


def _one_line(exc: BaseException) -> str:
    """An exception's message on one line (the CLI prints one line per error)."""
    return " ".join(str(exc).split()) or type(exc).__name__


def finite_difference_velocity(pos: np.ndarray, present: np.ndarray, fps: float) -> np.ndarray:
    """Velocities ``[T, P, 2]`` m/s: backward difference, forward difference at each first frame.

    docs/method.md §1: "finite difference of positions; at the first frame use the forward difference".
    A pedestrian present for a single frame gets zero velocity.
    """
    vel = np.zeros_like(pos)
    back = (pos[1:] - pos[:-1]) * fps  # velocity at frame t from (t-1, t)
    both = present[1:] & present[:-1]
    vel[1:][both] = back[both]
    # first frames: present at t, absent at t-1 (or t == 0) -> forward difference
    first = present.copy()
    first[1:] &= ~present[:-1]
    fwd_ok = first[:-1] & present[1:]
    vel[:-1][fwd_ok] = back[fwd_ok]
    return vel
