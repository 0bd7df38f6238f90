"""Rerun recordings (.rrd) of evaluated episodes: one small file per episode, written without a viewer.

An episode file holds only what is specific to the episode: the agent, its goal, the replaced
pedestrian's ground-truth path, the risk sectors, the action, the learned reward, running metrics
and the events. The crowd is the same for every episode of a scene, so it is written once per
scene in the scene layer (:mod:`socialnav.viz.scene_layer`); both share the scene's recording id
(:mod:`socialnav.viz.layout`, which also has the entity tree), so Rerun pools them when they are
opened together, and files of several methods for one pedestrian overlay. An episode file still
opens on its own: agent, path, goal, ground truth, risk sectors, plots and events, no crowd.

This module draws one episode (:class:`EpisodeWriter`, :func:`write_recording`) and gives its
recordings-index row (:func:`index_row`; the index's columns and its join with the episodes table are
an on-disk contract: :mod:`socialnav.artifacts`). Many episodes into one folder, in a writer process
beside the evaluation: :mod:`socialnav.viz.writer`. The columns' arrow encoding:
:mod:`socialnav.viz.arrow`.

One function per stream; every per-frame stream goes out as columns (``send_columns``) for the whole
episode at once. Every call is strict, so bad data raises instead of being dropped with a warning. The
same episode gives the same bytes: chunk and row ids come from the file name and the footer is written
in one order (:mod:`socialnav.viz.rrd`), so an evaluation rerun leaves the recordings (and the report)
as they were.

Size and time (rerun 0.41, measured). An entity costs ~2 KB and ~0.3 ms whatever it holds (its
chunk's schema, its columns in the file's footer, encoding), a row ~10-20 B (row id, frame), so an
episode is few entities with few rows: one static chunk for the paths; one chunk for the agent
with its pose, contact and risk colours every :data:`AGENT_STRIDE` frames (and at contact
changes), the sector geometry on its first row only and the events on theirs (sparse columns,
null elsewhere); one entity per plot panel sampled every :data:`PLOT_STRIDE` frames, the action
index where it changes. No style chunks (series are named by their entity path; ``socialnav view``
names and colours them), no blueprint, no second timeline. The columns are arrow arrays built
directly, not through the archetype helpers (~0.5 ms a call).
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr

from socialnav.config import EnvConfig, FeaturesConfig
from socialnav.data.scene import Scene
from socialnav.env.replay import EnvParams, Reason, contact_starts, make_observation, neighbours, wrap_angle
from socialnav.eval.outcome import outcome
from socialnav.eval.trace import EpisodeTrace
from socialnav.features.core import N_RISK_BINS, risk_levels
from socialnav.io import atomic_path
from socialnav.viz import arrow, rrd
from socialnav.viz.layout import (
    CONTACT_COLOUR,
    GOAL_COLOUR,
    GROUND_TRUTH_COLOUR,
    RISK_COLOURS,
    TIMELINE,
    agent_label,
    agent_path,
    method_colour,
    plot_path,
    scene_recording_id,
)
from socialnav.viz.rrd import StableRecording

DISTANCE_SERIES = ("to goal", "nearest pedestrian")
AGENT_STRIDE = 2                  # the agent's pose is drawn every 2nd frame (12.5 Hz), and at contact changes
PLOT_STRIDE = 10                  # plots are sampled every 10th frame (2.5 Hz), and at the last state
PATH_STRIDE = 5                   # static paths (agent, ground truth) keep every 5th point, and the last
PATH_QUANTUM = 1.0 / 128.0        # m: static paths are rounded to this (display only)
HEADING_ARROW = 0.45              # m: length of the agent's heading arrow
CIRCLE_POINTS = 24                # points of the body and goal outlines
SECTOR_ARC_POINTS = 7             # points per arc of a risk-sector outline
SECTOR_INSET = (np.deg2rad(2.0), 0.025)   # (rad, m) gap between neighbouring sector outlines
# Metrics of the episodes table quoted in the events log (when the row is given).
EVENT_METRICS = ("path_length_ratio", "time_to_goal_s", "min_ped_distance", "orientation_change_deg",
                 "intimate_fraction", "personal_fraction")

# ------------------------------------------------------------------ helpers
def _changed_rows(values: np.ndarray) -> np.ndarray:
    """Rows where a per-frame value differs from the previous row (row 0 always): latest-at holds the rest."""
    v = values.reshape(values.shape[0], -1)
    keep = np.ones(v.shape[0], bool)
    keep[1:] = (v[1:] != v[:-1]).any(axis=1)
    return np.flatnonzero(keep)


def _every(n: int, stride: int, extra: np.ndarray | None = None) -> np.ndarray:
    """Rows ``0, stride, 2·stride, ...``, the last row ``n - 1`` and ``extra`` rows, sorted, unique."""
    keep = np.zeros(n, bool)
    keep[::stride] = True
    keep[-1] = True
    if extra is not None:
        keep[extra] = True
    return np.flatnonzero(keep)


def _quantise(x: np.ndarray, quantum: float) -> np.ndarray:
    return (np.round(np.asarray(x, np.float64) / quantum) * quantum).astype(np.float32)


def _frames(trace: EpisodeTrace, rows: np.ndarray | slice = slice(None)) -> list[rr.TimeColumn]:
    return [rr.TimeColumn(TIMELINE, sequence=np.asarray(trace.frames, np.int64)[rows])]


def trace_risk_levels(scene: Scene, trace: EpisodeTrace, features: FeaturesConfig) -> np.ndarray:
    """``[n + 1, 16]`` int8 risk level per bin (0 high, 1 medium, 2 low) of every state of a trace.

    Uses ``trace.risk_levels`` when the rollout stored them, otherwise recomputes them with the
    feature code itself (:func:`socialnav.features.core.risk_levels`), all states in one batch.
    """
    if trace.risk_levels is not None:
        return np.asarray(trace.risk_levels, np.int8)
    n1 = trace.frames.shape[0]
    ped_pos, ped_vel, mask = neighbours(scene, trace.frames, np.full(n1, trace.col, np.int64))
    obs = make_observation(trace.pos, trace.heading, trace.heading, trace.speed,
                           np.broadcast_to(trace.goal, (n1, 2)), ped_pos, ped_vel, mask)
    return risk_levels(obs, features)


def trace_outcome(trace: EpisodeTrace) -> str:
    """The episode's outcome word (:data:`socialnav.eval.outcome.OUTCOMES`), as in the episodes table."""
    return str(outcome(trace.reason == Reason.GOAL, np.asarray(trace.in_contact, bool).any()))


def sector_outlines(r1: float, r2: float) -> list[np.ndarray]:
    """16 closed outlines ``[m, 2]`` in the agent frame: inner ring sectors 0..7, then outer 0..7.

    Sector k spans bearings (k ± 1/2)·45° (sector 0 centred on the heading, CCW), docs/method.md §3.
    Outlines are inset a little so neighbouring sectors do not draw over each other.
    """
    d_ang, d_rad = SECTOR_INSET
    half = np.pi / 8
    out = []
    for lo, hi in ((0.0, r1), (r1, r2)):
        for k in range(8):
            c = k * np.pi / 4
            a = np.linspace(c - half + d_ang, c + half - d_ang, SECTOR_ARC_POINTS)
            outer = (hi - d_rad) * np.stack([np.cos(a), np.sin(a)], axis=1)
            if lo == 0.0:
                inner = np.zeros((1, 2))
            else:
                inner = (lo + d_rad) * np.stack([np.cos(a[::-1]), np.sin(a[::-1])], axis=1)
            ring = np.concatenate([inner, outer, inner[:1]])
            out.append(ring.astype(np.float32))
    return out


def _decimated_path(points: np.ndarray) -> np.ndarray:
    return _quantise(points[_every(points.shape[0], PATH_STRIDE)], PATH_QUANTUM)


# ------------------------------------------------------------------ streams
RISK_RGBA = np.array([arrow.rgba(RISK_COLOURS[k][1]) for k in sorted(RISK_COLOURS)], np.uint32)


def circle(radius: float, points: int = CIRCLE_POINTS) -> np.ndarray:
    """A closed circle outline ``[points + 1, 2]`` about the origin."""
    a = np.linspace(0.0, 2 * np.pi, points + 1)
    return (radius * np.stack([np.cos(a), np.sin(a)], axis=1)).astype(np.float32)


def agent_strips(r1: float, r2: float, agent_radius: float) -> tuple[list[np.ndarray], np.ndarray]:
    """The agent's line strips in its own frame and their radii: the 16 risk-sector outlines, the body
    outline, the heading arrow (:data:`AGENT_STRIP_BODY`, :data:`AGENT_STRIP_HEADING`)."""
    head = np.array([[agent_radius, 0.0], [HEADING_ARROW, 0.0], [HEADING_ARROW - 0.1, 0.06], [HEADING_ARROW, 0.0],
                     [HEADING_ARROW - 0.1, -0.06]], np.float32)
    strips = [*sector_outlines(r1, r2), circle(agent_radius - 0.02), head]
    radii = np.array([0.012] * N_RISK_BINS + [0.04, 0.02], np.float32)
    return strips, radii


AGENT_STRIP_BODY, AGENT_STRIP_HEADING = N_RISK_BINS, N_RISK_BINS + 1


def log_paths(rec: StableRecording, scene: Scene, trace: EpisodeTrace, env: EnvParams) -> None:
    """Static, one chunk: the agent's whole path, the replaced pedestrian's ground-truth path and the goal
    circle (world frame). Ground truth and goal are the same in every method's file of a pedestrian, so
    overlaid files draw them on top of each other."""
    c = trace.col
    gt = scene.positions[scene.first[c]:scene.last[c] + 1, c]
    goal = circle(env.goal_radius) + np.asarray(trace.goal, np.float32)
    colour = method_colour(trace.method)
    colours = [arrow.rgba(colour[:3] + (150,)), arrow.rgba(GROUND_TRUTH_COLOUR), arrow.rgba(GOAL_COLOUR)]
    arrow.static(rec, agent_path(trace.method, trace.seed, trace.ped_id),
                 arrow.strips(arrow.D_STRIPS, [_decimated_path(trace.pos), _decimated_path(gt), goal]),
                 arrow.Arrow(arrow.D_STRIP_RADII, pa.array(np.array([0.025, 0.02, 0.03], np.float32))),
                 arrow.Arrow(arrow.D_STRIP_COLOURS, pa.array(np.array(colours, np.uint32))))


def episode_events(trace: EpisodeTrace, metrics: dict | None = None) -> list[tuple[int, str]]:
    """``(state row, text)`` of the events log: the start, every contact event, the end with its metrics."""
    starts = np.flatnonzero(contact_starts(trace.in_contact))
    end = f"end after {trace.n_steps} steps: {trace_outcome(trace)}"
    if metrics:
        shown = [f"{key} {metrics[key]:.3g}" for key in EVENT_METRICS
                 if key in metrics and metrics[key] is not None and np.isfinite(metrics[key])]
        end += ("; " + ", ".join(shown)) if shown else ""
    events = [(0, f"{agent_label(trace.method, trace.seed)} replaces pedestrian {trace.ped_id} of {trace.scene} "
                  f"(horizon {trace.horizon} steps)")]
    events += [(int(r), f"contact with a pedestrian (distance {trace.min_ped_dist[r]:.2f} m)") for r in starts]
    return events + [(trace.frames.size - 1, end)]


def log_agent(rec: StableRecording, trace: EpisodeTrace, levels: np.ndarray, strips: list[arrow.Arrow],
              metrics: dict | None = None) -> None:
    """The agent, one chunk: its pose per frame and, in its own frame, the risk sectors coloured by level, the
    body outline (red while in contact) and the heading arrow; the events log (:func:`episode_events`).

    ``strips`` (the batches of :func:`agent_strips`, the same for every episode) go on the first row only:
    latest-at holds them, and a chunk of their own would cost more than the geometry. The events are on
    their rows only. Both are sparse columns (null where absent, not empty).
    """
    base = agent_path(trace.method, trace.seed, trace.ped_id)
    colour = method_colour(trace.method)
    contact = np.asarray(trace.in_contact, bool)
    events = episode_events(trace, metrics)
    rows = _every(trace.frames.size, AGENT_STRIDE, np.concatenate([_changed_rows(contact), [r for r, _ in events]]))
    n = rows.size
    translation = np.zeros((n, 3), np.float32)
    translation[:, :2] = trace.pos[rows]
    half = 0.5 * trace.heading[rows]
    quaternion = np.zeros((n, 4), np.float32)      # xyzw, rotation about +z
    quaternion[:, 2] = np.sin(half)
    quaternion[:, 3] = np.cos(half)
    lines = np.empty((n, N_RISK_BINS + 2), np.uint32)
    lines[:, :N_RISK_BINS] = RISK_RGBA[np.asarray(levels, np.int64)[rows]]
    lines[:, AGENT_STRIP_BODY] = np.where(contact[rows], np.uint32(arrow.rgba(CONTACT_COLOUR)),
                                          np.uint32(arrow.rgba(colour)))
    lines[:, AGENT_STRIP_HEADING] = arrow.rgba(colour)
    first = np.zeros(n, bool)
    first[0] = True
    at = np.searchsorted(rows, [r for r, _ in events])
    per_row = np.bincount(at, minlength=n)
    rec.send_columns(base + "/agent", _frames(trace, rows), [
        arrow.rows(arrow.D_TRANSLATION, arrow.fixed(translation, arrow.VEC3_TYPE)),
        arrow.rows(arrow.D_QUATERNION, arrow.fixed(quaternion, arrow.QUAT_TYPE)),
        arrow.rows(arrow.D_STRIP_COLOURS, pa.array(lines.reshape(-1)), np.full(n, lines.shape[1])),
        *[arrow.sparse(b, first) for b in strips],
        arrow.sparse(arrow.Arrow(arrow.D_TEXT, pa.array([text for _, text in sorted(events, key=lambda e: e[0])],
                                                        pa.utf8())),
                     per_row > 0, per_row)], strict=True)


def _series(rec: StableRecording, path: str, values: np.ndarray, index: list[rr.TimeColumn],
            names: Sequence[str] | None = None) -> None:
    """One plot entity, one chunk: ``values [rows, k]``. No style chunk (~3 KB each): a series is named by
    its entity path, several by ``names`` carried on every row (LZ4 makes the repeats nearly free);
    ``socialnav view``'s blueprint names and colours them per method."""
    values = np.asarray(values, np.float64).reshape(values.shape[0], -1)
    rows, k = values.shape
    parts = np.full(rows, k)
    columns = [arrow.rows(arrow.D_SCALARS, pa.array(values.reshape(-1)), parts)]
    if names is not None:
        columns.append(arrow.rows(arrow.D_NAMES, pa.array(list(names) * rows, pa.utf8()), parts))
    rec.send_columns(path, index, columns, strict=True)


def log_plots(rec: StableRecording, trace: EpisodeTrace, fps: float) -> None:
    """The panels of :data:`socialnav.viz.layout.PANELS`: distance to goal and to the nearest pedestrian (m),
    speed (m/s), turn rate (deg/s, heading change between plot samples), action index (where it changes;
    not for controllers without actions), learned reward (IRL methods)."""
    m, k, p = trace.method, trace.seed, trace.ped_id
    rows = _every(trace.frames.size, PLOT_STRIDE)
    index = _frames(trace, rows)
    to_goal = np.hypot(*(trace.pos[rows] - trace.goal[None, :]).T)
    nearest = np.where(np.isfinite(trace.min_ped_dist[rows]), trace.min_ped_dist[rows], np.nan)
    _series(rec, plot_path("distance", m, k, p), np.stack([to_goal, nearest], axis=1), index,
            names=DISTANCE_SERIES)
    _series(rec, plot_path("speed", m, k, p), trace.speed[rows], index)
    seconds = np.diff(trace.frames[rows]) / fps
    turn = np.concatenate([[0.0], np.rad2deg(wrap_angle(np.diff(trace.heading[rows]))) / np.maximum(seconds, 1e-9)])
    _series(rec, plot_path("turn", m, k, p), turn, index)
    if trace.n_steps and (trace.actions >= 0).all():     # ground_truth has no actions
        change = _every(trace.n_steps, trace.n_steps, _changed_rows(trace.actions))   # changes and the last step
        _series(rec, plot_path("action", m, k, p), trace.actions[change], _frames(trace, change))
    if trace.reward is not None:
        _series(rec, plot_path("reward", m, k, p), np.asarray(trace.reward, np.float64)[rows], index)


# ------------------------------------------------------------------ files
def recording_name(trace: EpisodeTrace) -> str:
    """``<method>__<dataset>__seed<k>__<scene>__ped<id>.rrd``."""
    name = f"{trace.method}__{trace.dataset}__seed{trace.seed}__{trace.scene}__ped{trace.ped_id}.rrd"
    if not re.fullmatch(r"[A-Za-z0-9_.\-]+", name):
        raise ValueError(f"recording name {name!r} has characters that do not belong in a file name")
    return name


class EpisodeWriter:
    """Writes episode files, reusing one recording stream per scene recording id.

    A new ``RecordingStream`` with its own sink costs ~30 ms; one stream that gets a fresh in-memory
    sink per file costs almost nothing, and each file still holds only its own episode. Use as a
    context manager (closes the streams).
    """

    def __init__(self, env: EnvConfig, features: FeaturesConfig) -> None:
        self.env = env
        self.features = features
        self._streams: dict[str, rr.RecordingStream] = {}
        strips, radii = agent_strips(features.r1, features.r2, env.agent_radius)
        self._strips = [arrow.strips(arrow.D_STRIPS, strips),
                        arrow.Arrow(arrow.D_STRIP_RADII, pa.array(radii.astype(np.float32)))]

    def __enter__(self) -> EpisodeWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        for rec in self._streams.values():
            rec.disconnect()
        self._streams.clear()

    @contextmanager
    def _stream(self, recording_id: str) -> Iterator[rr.RecordingStream]:
        rec = self._streams.get(recording_id)
        if rec is None:
            rec = rrd.stream(recording_id)   # no properties, no batcher: every chunk is sent whole, ids kept
            self._streams[recording_id] = rec
        try:
            yield rec
        except BaseException:
            # A failed episode may leave rows in the stream's batcher: never let them reach the next file.
            self._streams.pop(recording_id).disconnect()
            raise

    def write(self, path: Path, scene: Scene, trace: EpisodeTrace, metrics: dict | None = None,
              atomic: bool = True) -> int:
        """Write one episode as a .rrd file. Returns its size in bytes.

        Args:
            path: the .rrd file to write.
            scene: the scene the episode ran in (``scene.name == trace.scene``).
            trace: the episode.
            metrics: the episode's row of the episodes table, if any (a few metrics go into the events log).
            atomic: write a temporary file and rename it (False: inside a folder that is itself renamed into
                place, like :func:`write_recordings`'s).
        """
        path = Path(path)
        if scene.name != trace.scene:
            raise ValueError(f"trace of scene {trace.scene!r} cannot be drawn on scene {scene.name!r}")
        env_params = EnvParams.from_config(self.env, fps=scene.fps)
        levels = trace_risk_levels(scene, trace, self.features)
        if levels.shape != (trace.frames.size, N_RISK_BINS):
            raise ValueError(f"risk levels must be [{trace.frames.size}, {N_RISK_BINS}], got {levels.shape}")
        with self._stream(scene_recording_id(scene.name)) as rec:
            sink = rr.binary_stream(rec)   # = rec.binary_stream(), which mypy cannot bind
            out = StableRecording(rec, path.name)     # ids from the file name: same episode, same bytes
            log_paths(out, scene, trace, env_params)
            log_agent(out, trace, levels, self._strips, metrics)
            log_plots(out, trace, scene.fps)
            data = sink.read(flush=True)
        if not data:
            raise RuntimeError(f"{path}: the recording stream returned no data")
        data = rrd.canonical(data, path.name)
        if atomic:
            with atomic_path(path) as tmp:
                tmp.write_bytes(data)
        else:
            path.write_bytes(data)
        return len(data)


def write_recording(path: Path, scene: Scene, trace: EpisodeTrace, env: EnvConfig, features: FeaturesConfig,
                    metrics: dict | None = None) -> int:
    """Write one episode as a .rrd file (atomically); returns its size in bytes. See :meth:`EpisodeWriter.write`.

    ``env``: the ``env`` params section (agent and goal radii); ``features``: the ``features`` section
    (risk rings r1/r2, risk levels of a trace without them).
    """
    with EpisodeWriter(env, features) as writer:
        return writer.write(path, scene, trace, metrics)


def index_row(trace: EpisodeTrace, file: str) -> dict:
    """The recordings-index row of a trace, its columns :data:`socialnav.artifacts.RECORDINGS_INDEX_COLUMNS` in their
    order (``bytes`` is added by the writer); ``outcome`` in the episodes table's vocabulary (:func:`trace_outcome`)."""
    starts = contact_starts(trace.in_contact)
    lo = np.minimum(trace.pos.min(axis=0), trace.goal)      # the agent's path and its goal, m
    hi = np.maximum(trace.pos.max(axis=0), trace.goal)
    return {
        "file": file, "method": trace.method, "dataset": trace.dataset, "seed": int(trace.seed),
        "scene": trace.scene, "ped_id": int(trace.ped_id),
        "outcome": trace_outcome(trace),
        "collided": bool(starts.any()),
        "contact_events": int(starts.sum()),
        "n_steps": trace.n_steps,
        # What `socialnav view` needs to lay several files out: time span, area, which plots have data.
        "first_frame": int(trace.frames[0]),
        "last_frame": int(trace.frames[-1]),
        "x_min": float(lo[0]), "y_min": float(lo[1]), "x_max": float(hi[0]), "y_max": float(hi[1]),
        "has_actions": bool(trace.n_steps and (trace.actions >= 0).all()),
        "has_reward": trace.reward is not None,
    }

