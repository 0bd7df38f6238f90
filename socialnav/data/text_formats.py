"""Parsers for frame-indexed metre trajectories: Social-GAN ``.txt`` and ETH ``obsmat.txt``.

- Social-GAN (docs/data.md §2b): whitespace-separated ``frame ped_id x y``, metres,
  one row every 10 video frames (2.5 fps for UCY).
- ETH ``obsmat.txt`` (§2c): ``frame ped_id pos_x pos_z pos_y v_x v_z v_y``; positions are
  columns 2 (x) and 4 (y), metres; ``pos_z``/``v_z`` are unused.

The frame indices are video frames. The annotation time step is never assumed: it is the
frame spacing divided by the stated video fps (``data.scenes.<scene>.video_fps``); a stated
``frame_step`` makes every row off that step an error naming its line (the spacing reported is
always the one measured). Pedestrians with fewer than ``data.min_track_rows`` rows are dropped,
a track is split at a gap longer than ``data.max_gap_s`` and steps faster than ``data.max_speed``
are reported, each counted in ``<scene>.json``. Every pedestrian is
resampled over its own span to the environment's rate (``params.data.fps``) with
``data.interpolation`` (linear or PCHIP), producing a Scene whose velocities are finite
differences (docs/method.md §1). The obsmat velocities are not used, so both formats give the
same kind of Scene as the .vsp parser.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from socialnav.config import DataConfig
from socialnav.data.interpolate import Interpolation, Track, fast_motion, fastest, resample_tracks, split_at_gaps
from socialnav.data.scene import Scene
from socialnav.errors import InputError


@dataclass(frozen=True)
class TextFormat:
    """A whitespace-separated row format.

    Attributes:
        n_columns: columns per row.
        columns: indices of the frame, ped_id, x and y columns.
        layout: the row layout, for messages.
    """

    n_columns: int
    columns: tuple[int, int, int, int]
    layout: str


# Range checks of a row (generous: the UCY and ETH scenes span tens of metres and ~10^4 frames).
# Beyond them a number is damage: it would make inf velocities (|x| = 1e300) or ask for a dense
# scene of any size (a frame of 7e9).
MAX_ABS_METRES = 1e4           # |x|, |y| in metres
MAX_FRAME = 10_000_000         # frames lie in [0, MAX_FRAME] (111 hours at 25 fps)
MAX_PED_ID = 1_000_000_000     # |ped_id|: an int64 for sure, and more pedestrians than any data set has

SOCIAL_GAN = TextFormat(4, (0, 1, 2, 3), "'frame ped_id x y'")
OBSMAT = TextFormat(8, (0, 1, 2, 4), "'frame ped_id pos_x pos_z pos_y v_x v_z v_y'")


@dataclass(frozen=True)
class TextScene:
    """A parsed and resampled text-format file with its provenance.

    Attributes:
        scene: the Scene at ``fps`` (metres, m/s).
        video_fps: frames per second of the file's frame indices.
        frame_step: most common spacing of consecutive frames of a pedestrian in the file, video frames
            (measured, also when a step was stated).
        frame_step_stated: the step ``data.scenes.<scene>.frame_step`` states, or None.
        annotation_dt: ``frame_step / video_fps``, seconds between annotated rows.
        dropped: pedestrians left out, ``{"ped_id", "line", "reason"}`` (and ``rows`` for too short ones).
        splits: tracks cut at a gap, ``{"ped_id", "new_ped_id", "line", "gap_frames"}``.
        fast: pedestrians with a step faster than data.max_speed, ``{"ped_id", "speed_mps", "line"}``.
        fastest_mps: the fastest step between consecutive rows of any kept pedestrian, m/s.
        source: the file read.
    """

    scene: Scene
    video_fps: float
    frame_step: int
    frame_step_stated: int | None
    annotation_dt: float
    dropped: list[dict]
    splits: list[dict]
    fast: list[dict]
    fastest_mps: float
    source: Path


def read_rows(path: str | Path, fmt: TextFormat = SOCIAL_GAN) -> tuple[np.ndarray, np.ndarray]:
    """Read ``frame, ped_id, x, y`` rows; return them ``[N, 4]`` float64 and their line numbers ``[N]``.

    Raises InputError (file, line, what was expected) on a wrong column count, a non-numeric
    or non-finite field, a non-integer frame or pedestrian id, a value outside the range checks
    (:data:`MAX_FRAME`, :data:`MAX_PED_ID`, :data:`MAX_ABS_METRES`), or an empty file. A UTF-8
    byte-order mark at the start is accepted.
    """
    path = Path(path)
    n_cols, cols, desc = fmt.n_columns, fmt.columns, fmt.layout
    try:
        text = path.read_text(encoding="utf-8-sig")   # a byte-order mark at the start is dropped
    except FileNotFoundError:
        raise InputError(f"{path}: file not found; expected rows {desc}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read as text: {e}") from None
    rows: list[list[float]] = []
    linenos: list[int] = []
    for i, line in enumerate(text.splitlines(), start=1):
        fields = line.split()
        if not fields:
            continue
        if len(fields) != n_cols:
            raise InputError(f"{path}:{i}: expected {n_cols} columns {desc}, got {len(fields)}: {line.strip()!r}")
        try:
            values = [float(fields[c]) for c in cols]
        except ValueError:
            raise InputError(f"{path}:{i}: expected numbers {desc}, got {line.strip()!r}") from None
        if not np.isfinite(values).all():
            raise InputError(f"{path}:{i}: expected finite numbers, got {line.strip()!r}")
        if values[0] != round(values[0]) or values[1] != round(values[1]):
            raise InputError(f"{path}:{i}: expected integer frame and pedestrian id, got {line.strip()!r}")
        if not 0 <= values[0] <= MAX_FRAME:
            raise InputError(f"{path}:{i}: frame out of range: expected an integer frame in [0, {MAX_FRAME}], got "
                             f"{line.strip()!r}")
        if abs(values[1]) > MAX_PED_ID:
            raise InputError(f"{path}:{i}: pedestrian id out of range: expected |ped_id| <= {MAX_PED_ID}, got "
                             f"{line.strip()!r}")
        if abs(values[2]) > MAX_ABS_METRES or abs(values[3]) > MAX_ABS_METRES:
            raise InputError(f"{path}:{i}: position out of range: expected |x|, |y| <= {MAX_ABS_METRES:g} metres, "
                             f"got {line.strip()!r}")
        rows.append(values)
        linenos.append(i)
    if not rows:
        raise InputError(f"{path}: empty file; expected rows {desc}")
    return np.array(rows, np.float64), np.array(linenos, np.int64)


def rows_to_tracks(path: Path, rows: np.ndarray, linenos: np.ndarray,
                   frame_step: int | None = None) -> tuple[list[Track], int]:
    """Group rows by pedestrian (frames sorted); return the tracks (single rows too) and the measured step.

    The measured step is the most common spacing of consecutive frames of a pedestrian (the
    smallest of equals), whatever ``frame_step`` says: it is what ``<scene>.json`` reports. A
    repeated ``(frame, ped_id)`` is an InputError naming both lines, and so is, with a stated
    ``frame_step``, a row whose frame is not on that step (``(frame - first frame) % step``).
    """
    if frame_step is not None:
        frames = rows[:, 0].astype(np.int64)
        off = np.flatnonzero((frames - frames.min()) % frame_step != 0)
        if off.size:
            i = int(off[np.argmin(linenos[off])])
            raise InputError(f"{path}:{int(linenos[i])}: frame {frames[i]} is not on the stated annotation step "
                             f"(frame_step {frame_step} from frame {frames.min()}); expected frames "
                             f"{frames.min()} + k·{frame_step}")
    order = np.lexsort((rows[:, 0], rows[:, 1]))  # by pedestrian, then frame
    rows, linenos = rows[order], linenos[order]
    ped = rows[:, 1].astype(np.int64)
    frame = rows[:, 0].astype(np.int64)
    same = (ped[1:] == ped[:-1]) & (frame[1:] == frame[:-1])
    if same.any():
        j = int(np.flatnonzero(same)[0])
        a, b = sorted((int(linenos[j]), int(linenos[j + 1])))
        raise InputError(f"{path}:{b}: pedestrian {ped[j]} at frame {frame[j]} appears twice (lines {a} and {b}); "
                         f"expected one row per pedestrian and frame")
    steps = np.diff(frame)[ped[1:] == ped[:-1]]
    # The most common step (the smallest of equals); no bincount: steps reach MAX_FRAME.
    values, counts = np.unique(steps, return_counts=True)
    measured = int(values[counts.argmax()]) if steps.size else 1
    starts = np.flatnonzero(np.r_[True, ped[1:] != ped[:-1]])
    ends = np.r_[starts[1:], ped.size]
    tracks = [Track(ped_id=int(ped[s]), frames=rows[s:e, 0].copy(), xy=rows[s:e, 2:4].copy(), lines=linenos[s:e].copy())
              for s, e in zip(starts, ends, strict=True)]
    return tracks, measured


def drop_short(tracks: list[Track], min_rows: int) -> tuple[list[Track], list[dict]]:
    """The tracks with at least ``min_rows`` rows, and ``{"ped_id", "line", "rows", "reason"}`` of the others."""
    kept = [t for t in tracks if t.n_samples >= min_rows]
    dropped = [{"ped_id": t.ped_id, "line": t.line(), "rows": t.n_samples,
                "reason": f"{t.n_samples} row{'s' if t.n_samples != 1 else ''} < min_track_rows {min_rows}"}
               for t in tracks if t.n_samples < min_rows]
    return kept, dropped


def load_text_scene(
    path: str | Path,
    name: str,
    *,
    fmt: TextFormat,
    video_fps: float,
    fps: float,
    method: Interpolation = "linear",
    frame_step: int | None = None,
    min_rows: int = DataConfig.model_fields["min_track_rows"].default,
    max_gap_s: float = DataConfig.model_fields["max_gap_s"].default,
    max_speed: float = DataConfig.model_fields["max_speed"].default,
) -> TextScene:
    """Read a frame-indexed metre file and resample every pedestrian to ``fps`` (``method``).

    Messy real data: a track is split where consecutive rows are more than ``max_gap_s``
    apart (:func:`~socialnav.data.interpolate.split_at_gaps`), pieces with fewer than ``min_rows``
    rows are dropped, and steps faster than ``max_speed`` m/s are reported; all of it counted in the
    returned :class:`TextScene`.
    """
    path = Path(path)
    if not video_fps > 0:
        raise InputError(f"{path}: video_fps must be positive, got {video_fps}")
    rows, linenos = read_rows(path, fmt)
    tracks, step = rows_to_tracks(path, rows, linenos, frame_step)
    next_id = int(max(t.ped_id for t in tracks)) + 1
    tracks, splits = split_at_gaps(tracks, max_gap_s * video_fps, next_id)
    tracks, dropped = drop_short(tracks, min_rows)
    if not tracks:
        raise InputError(f"{path}: no pedestrian has {min_rows} or more rows (data.min_track_rows); expected "
                         f"trajectories {fmt.layout}")
    fast = fast_motion(tracks, video_fps, max_speed)
    scene, unsampled = resample_tracks(name, tracks, video_fps=video_fps, fps=fps, method=method, source=path)
    first_line = {t.ped_id: t.line() for t in tracks}
    dropped += [{"ped_id": d["ped_id"], "line": first_line[d["ped_id"]], "reason": d["reason"]} for d in unsampled]
    dropped.sort(key=lambda d: d["ped_id"])
    return TextScene(scene=scene, video_fps=float(video_fps), frame_step=step, frame_step_stated=frame_step,
                     annotation_dt=step / video_fps, dropped=dropped, splits=splits, fast=fast,
                     fastest_mps=fastest(tracks, video_fps), source=path)


def load_social_gan(path: str | Path, name: str, *, video_fps: float,
                    config: DataConfig | None = None, frame_step: int | None = None) -> TextScene:
    """Social-GAN ``frame ped_id x y`` file → Scene at ``config.fps`` (``config.interpolation``)."""
    config = config or DataConfig()
    return load_text_scene(path, name, fmt=SOCIAL_GAN, video_fps=video_fps, fps=config.fps,
                           method=config.interpolation, frame_step=frame_step, min_rows=config.min_track_rows,
                           max_gap_s=config.max_gap_s, max_speed=config.max_speed)


def load_obsmat(path: str | Path, name: str, *, video_fps: float,
                config: DataConfig | None = None, frame_step: int | None = None) -> TextScene:
    """ETH ``obsmat.txt`` (x = column 2, y = column 4) → Scene at ``config.fps`` (``config.interpolation``)."""
    config = config or DataConfig()
    return load_text_scene(path, name, fmt=OBSMAT, video_fps=video_fps, fps=config.fps,
                           method=config.interpolation, frame_step=frame_step, min_rows=config.min_track_rows,
                           max_gap_s=config.max_gap_s, max_speed=config.max_speed)


def social_gan_rows(path: str | Path) -> np.ndarray:
    """The rows of a Social-GAN file, ``[N, 4]`` float64 ``frame, ped_id, x, y``."""
    return read_rows(path, SOCIAL_GAN)[0]


def obsmat_rows(path: str | Path) -> np.ndarray:
    """The rows of an obsmat file reduced to ``[N, 4]`` float64 ``frame, ped_id, x, y``."""
    return read_rows(path, OBSMAT)[0]
