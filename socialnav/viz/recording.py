"""Rerun recordings (.rrd) of evaluated episodes: one file per episode, written without a viewer.

This module is the only place in the project that imports ``rerun``. One function per stream;
every per-frame stream goes out as columns (``send_columns``) for the whole episode at once,
static things (scene bounds, goal, ground truth, risk-sector geometry, styles) once.

Entity tree (metres, the scene's world frame):

- ``world/bounds`` (static box), ``world/goal`` (static disc of the goal radius),
  ``world/ground_truth`` (static path of the replaced pedestrian),
  ``world/trail`` (the agent's path: one dot per step, drawn accumulated up to the time
  cursor by the blueprint).
- ``world/pedestrians``: everyone on screen per frame, discs (``Points2D``, class id = pedestrian
  id, labels from a static annotation context) and velocity arrows (``Arrows2D``, 0.5 s ahead).
- ``world/agent``: per-frame pose as a transform (translation + rotation about z); under it, in
  the agent's own frame, ``body`` (disc, red while in contact, and heading arrow) and ``risk``
  (the 16 risk bins of METHOD.md §3 as annular-sector outlines, class id = risk level).
- ``plots/state``: distance to goal, nearest-pedestrian distance, speed, cumulative contact
  events (and ``plots/state/reward``, the learned reward); ``plots/action``: action index,
  heading change, speed change.
- ``events``: text log of contacts and of the end of the episode.

Timelines: ``frame`` (the scene's local frame) and ``time`` (seconds since the episode start).

Size (students001, ~250 KB per episode): a fixed ~60 KB (blueprint ~26 KB, static chunks; every
chunk and component carries ~1 KB of schema) plus ~400-550 B per step, mostly pedestrians (~50 on
screen). So pedestrians are drawn every ``PEDESTRIAN_STRIDE``-th frame, and every frame while one
is within ``FULL_RATE_CONTACT_FACTOR`` contact distances of the agent; their positions are
rounded to ``POSITION_QUANTUM`` (display only: metrics come from the exact trace) and sent in
chunks of ``PEDESTRIAN_CHUNK_FRAMES`` rows: the .rrd encoder compresses each chunk on its own
(LZ4), and in a chunk that small the arrow origins, equal to the disc positions, cost almost
nothing. Every call is strict, so bad data raises instead of being dropped with a warning.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import rerun as rr
import rerun.blueprint as rrb

from socialnav.artifacts import RecordingsFolder
from socialnav.config import EnvConfig, FeaturesConfig
from socialnav.data.scene import Scene
from socialnav.env.replay import EnvParams, Reason, contact_starts, make_observation, neighbours, wrap_angle
from socialnav.eval.outcome import outcome
from socialnav.eval.trace import EpisodeTrace
from socialnav.features.core import N_RISK_BINS, risk_levels
from socialnav.io import atomic_dir, atomic_path

APPLICATION_ID = "socialnav"
POSITION_QUANTUM = 1.0 / 32.0     # m: pedestrian positions / arrows are rounded to this for display
PEDESTRIAN_CHUNK_FRAMES = 50      # pedestrian rows per chunk (see module docstring)
PEDESTRIAN_STRIDE = 4            # pedestrians are drawn every 4th frame (6.25 Hz) ...
FULL_RATE_CONTACT_FACTOR = 2.0   # ... and every frame while one is within 2 contact distances
TRAIL_QUANTUM = 1.0 / 128.0       # m: the agent's trail dots
ARROW_QUANTUM = 1.0 / 32.0        # m: velocity arrows (display only) are rounded to this
ARROW_SECONDS = 0.5               # velocity arrows show where a pedestrian is 0.5 s later
HEADING_ARROW = 0.45              # m: length of the agent's heading arrow
SECTOR_ARC_POINTS = 7             # points per arc of a risk-sector outline
SECTOR_INSET = (np.deg2rad(2.0), 0.025)   # (rad, m) gap between neighbouring sector outlines

# Colours (RGBA).
PEDESTRIAN_COLOUR = (90, 140, 220, 255)
AGENT_COLOUR = (250, 250, 250, 255)
CONTACT_COLOUR = (235, 40, 40, 255)
GOAL_COLOUR = (60, 200, 90, 160)
GROUND_TRUTH_COLOUR = (170, 170, 170, 200)
TRAIL_COLOUR = (250, 220, 80, 255)
BOUNDS_COLOUR = (120, 120, 120, 255)
RISK_COLOURS = {0: ("high", (235, 40, 40, 255)), 1: ("medium", (245, 150, 30, 255)), 2: ("low", (60, 190, 80, 120))}

KEYS = ("method", "dataset", "seed", "scene", "ped_id")


# ------------------------------------------------------------------ helpers
class _Index:
    """The two time columns of an episode, sliced per stream: ``frame`` (scene frame) and ``time`` (s)."""

    def __init__(self, frames: np.ndarray, fps: float) -> None:
        self.frames = np.asarray(frames, np.int64)
        self.seconds = (self.frames - self.frames[0]) / fps

    def __call__(self, rows: np.ndarray | slice = slice(None)) -> list[rr.TimeColumn]:
        return [rr.TimeColumn("frame", sequence=self.frames[rows]),
                rr.TimeColumn("time", duration=self.seconds[rows])]


def _changed_rows(values: np.ndarray) -> np.ndarray:
    """Rows where a per-frame value differs from the previous row (row 0 always): latest-at holds the rest."""
    v = values.reshape(values.shape[0], -1)
    keep = np.ones(v.shape[0], bool)
    keep[1:] = (v[1:] != v[:-1]).any(axis=1)
    return np.flatnonzero(keep)


def _quantise(x: np.ndarray, quantum: float = POSITION_QUANTUM) -> np.ndarray:
    return (np.round(np.asarray(x, np.float64) / quantum) * quantum).astype(np.float32)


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

    Sector k spans bearings (k ± 1/2)·45° (sector 0 centred on the heading, CCW), METHOD.md §3.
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


# ------------------------------------------------------------------ streams
def _on_screen(scene: Scene, trace: EpisodeTrace) -> np.ndarray:
    """``[n + 1, K]`` scene columns on screen at each state's frame (-1: none), the replaced one removed."""
    frames = trace.frames
    in_scene = frames < scene.n_frames
    slots = np.full((frames.size, scene.peak_concurrency), -1, np.int32)
    slots[in_scene] = scene.frame_slots[frames[in_scene]]
    return np.where(slots == trace.col, -1, slots)


def _shown_columns(scene: Scene, trace: EpisodeTrace) -> np.ndarray:
    slots = _on_screen(scene, trace)
    return np.unique(slots[slots >= 0])


def log_scene(rec: rr.RecordingStream, scene: Scene, trace: EpisodeTrace, env: EnvParams) -> None:
    """Static: scene bounds, goal, the replaced pedestrian's ground truth, pedestrian labels and style."""
    xmin, ymin, xmax, ymax = scene.bounds
    rec.log("world/bounds", rr.Boxes2D(mins=[xmin, ymin], sizes=[xmax - xmin, ymax - ymin],
                                       colors=[BOUNDS_COLOUR], labels=[scene.name]), static=True, strict=True)
    rec.log("world/goal", rr.Points2D([trace.goal], radii=[env.goal_radius], colors=[GOAL_COLOUR],
                                      labels=["goal"]), static=True, strict=True)
    c = trace.col
    gt = scene.positions[scene.first[c]:scene.last[c] + 1, c]
    rec.log("world/ground_truth", rr.LineStrips2D([gt], radii=[0.02], colors=[GROUND_TRUTH_COLOUR],
                                                  labels=[f"ground truth (ped {trace.ped_id})"]),
            static=True, strict=True)
    # Labels of the pedestrians this episode shows (class id = pedestrian id).
    ids = [int(i) for i in scene.ped_ids[_shown_columns(scene, trace)]]
    labels = rr.AnnotationContext(
        [rr.ClassDescription(info=rr.AnnotationInfo(id=i, label=str(i), color=PEDESTRIAN_COLOUR)) for i in ids])
    rec.log("world/pedestrians", labels, rr.Points2D.from_fields(radii=[env.ped_radius], show_labels=True),
            rr.Arrows2D.from_fields(radii=[0.015], colors=[PEDESTRIAN_COLOUR]), static=True, strict=True)


def pedestrian_rows(trace: EpisodeTrace, near: float) -> np.ndarray:
    """States whose frame gets a pedestrian row: every ``PEDESTRIAN_STRIDE``-th, the last, and every state
    with a pedestrian within ``near`` metres of the agent (interactions play at the full frame rate)."""
    t = np.arange(trace.frames.size)
    keep = (t % PEDESTRIAN_STRIDE == 0) | (np.asarray(trace.min_ped_dist) <= near)
    keep[-1] = True
    return np.flatnonzero(keep)


def log_pedestrians(rec: rr.RecordingStream, scene: Scene, trace: EpisodeTrace, index: _Index,
                    near: float) -> None:
    """Everyone on screen except the replaced pedestrian (disc, id, velocity arrow), at the rows of
    :func:`pedestrian_rows`; latest-at holds them in between."""
    sel = pedestrian_rows(trace, near)
    frames = trace.frames[sel]
    slots = _on_screen(scene, trace)[sel]
    mask = slots >= 0
    lengths = mask.sum(axis=1)
    rows, k = np.nonzero(mask)
    cols = slots[rows, k]
    pos = _quantise(scene.positions[frames[rows], cols])
    arrows = _quantise(scene.velocities[frames[rows], cols] * ARROW_SECONDS, ARROW_QUANTUM)
    ids = scene.ped_ids[cols].astype(np.uint16)
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    for a in range(0, sel.size, PEDESTRIAN_CHUNK_FRAMES):
        b = min(a + PEDESTRIAN_CHUNK_FRAMES, sel.size)
        sl = slice(offsets[a], offsets[b])
        part = lengths[a:b]
        columns = [*rr.Points2D.columns(positions=pos[sl], class_ids=ids[sl]).partition(part),
                   *rr.Arrows2D.columns(origins=pos[sl], vectors=arrows[sl]).partition(part)]
        rec.send_columns("world/pedestrians", index(sel[a:b]), columns, strict=True)


def log_agent(rec: rr.RecordingStream, trace: EpisodeTrace, env: EnvParams, index: _Index) -> None:
    """The agent: pose per frame (transform), static body and heading arrow, contact colour, path and trail."""
    n1 = trace.frames.size
    translation = np.zeros((n1, 3), np.float32)
    translation[:, :2] = trace.pos
    half = 0.5 * trace.heading
    quaternion = np.zeros((n1, 4), np.float32)      # xyzw, rotation about +z
    quaternion[:, 2] = np.sin(half)
    quaternion[:, 3] = np.cos(half)
    rec.send_columns("world/agent", index(), rr.Transform3D.columns(translation=translation,
                                                                    quaternion=quaternion), strict=True)
    rec.log("world/agent/body", rr.Points2D.from_fields(positions=[[0.0, 0.0]], radii=[env.agent_radius],
                                                         labels=["agent"]),
            rr.Arrows2D(vectors=[[HEADING_ARROW, 0.0]], colors=[AGENT_COLOUR], radii=[0.02]), static=True, strict=True)
    contact = np.asarray(trace.in_contact, bool)
    rows = _changed_rows(contact)
    colours = np.where(contact[rows, None], np.array(CONTACT_COLOUR, np.uint8), np.array(AGENT_COLOUR, np.uint8))
    rec.send_columns("world/agent/body", index(rows), rr.Points2D.columns(colors=colours), strict=True)
    rec.log("world/trail", rr.Points2D.from_fields(radii=[0.02], colors=[TRAIL_COLOUR]), static=True, strict=True)
    rec.send_columns("world/trail", index(), rr.Points2D.columns(positions=_quantise(trace.pos, TRAIL_QUANTUM)),
                     strict=True)


def log_risk(rec: rr.RecordingStream, levels: np.ndarray, r1: float, r2: float, index: _Index) -> None:
    """The 16 risk bins around the agent, rotating with it, coloured by level (only rows that change)."""
    classes = rr.AnnotationContext([rr.ClassDescription(info=rr.AnnotationInfo(id=k, label=name, color=c))
                                    for k, (name, c) in RISK_COLOURS.items()])
    rec.log("world/agent/risk", classes, rr.LineStrips2D(sector_outlines(r1, r2), radii=[0.012]),
            static=True, strict=True)
    rows = _changed_rows(levels)
    rec.send_columns("world/agent/risk", index(rows),
                     rr.LineStrips2D.columns(class_ids=levels[rows].reshape(-1).astype(np.uint16)).partition(
                         np.full(rows.size, 16)), strict=True)


def _series(rec: rr.RecordingStream, path: str, names: Sequence[str], values: np.ndarray,
            index_cols: list[rr.TimeColumn], colours: Iterable[tuple[int, int, int, int]] | None = None) -> None:
    """One plot entity: static series style, then all rows at once (``values [rows, len(names)]``)."""
    values = np.asarray(values, np.float64).reshape(values.shape[0], -1)
    style = rr.SeriesLines(names=list(names), widths=[1.5] * len(names),
                           **({} if colours is None else {"colors": list(colours)}))
    rec.log(path, style, static=True, strict=True)
    rec.send_columns(path, index_cols, rr.Scalars.columns(scalars=values.reshape(-1)).partition(
        np.full(values.shape[0], values.shape[1])), strict=True)


def log_metrics(rec: rr.RecordingStream, trace: EpisodeTrace, index: _Index) -> None:
    """Running metrics per state, one plot: distance to goal, nearest pedestrian, speed, cumulative contacts."""
    to_goal = np.hypot(*(trace.pos - trace.goal[None, :]).T)
    nearest = np.where(np.isfinite(trace.min_ped_dist), trace.min_ped_dist, np.nan)
    events = np.cumsum(contact_starts(trace.in_contact))
    _series(rec, "plots/state", ["distance to goal (m)", "nearest pedestrian (m)", "speed (m/s)", "contact events"],
            np.stack([to_goal, nearest, trace.speed, events], axis=1), index(),
            colours=[GOAL_COLOUR[:3] + (255,), PEDESTRIAN_COLOUR, TRAIL_COLOUR, CONTACT_COLOUR])


def log_actions(rec: rr.RecordingStream, trace: EpisodeTrace, index: _Index) -> None:
    """The step taken at each state, one plot: action index (NaN if not action-based), heading change (deg),
    speed change (cm/s, so the three share one scale).

    Heading and speed changes come from the trace itself, so they are right for every controller.
    """
    if trace.n_steps == 0:
        return
    steps = np.arange(trace.n_steps)
    dh = np.rad2deg(wrap_angle(trace.heading[1:] - trace.heading[:-1]))
    dv = 100.0 * (trace.speed[1:] - trace.speed[:-1])
    idx = np.where(trace.actions >= 0, trace.actions, np.nan)
    _series(rec, "plots/action", ["action index", "heading change (deg)", "speed change (cm/s)"],
            np.stack([idx, dh, dv], axis=1), index(steps))


def log_reward(rec: rr.RecordingStream, trace: EpisodeTrace, index: _Index) -> None:
    if trace.reward is not None:
        _series(rec, "plots/state/reward", ["learned reward"], np.asarray(trace.reward, np.float64)[:, None], index())


def log_events(rec: rr.RecordingStream, trace: EpisodeTrace, index: _Index) -> None:
    """Text log: start, every contact event, and why the episode ended."""
    starts = np.flatnonzero(contact_starts(trace.in_contact))
    rows = np.concatenate([[0], starts, [trace.frames.size - 1]]).astype(np.int64)
    text = [f"{trace.method} seed {trace.seed}: replaces pedestrian {trace.ped_id} of {trace.scene} "
            f"(horizon {trace.horizon} steps)"]
    text += [f"contact with a pedestrian (distance {trace.min_ped_dist[r]:.2f} m)" for r in starts]
    text += [f"end after {trace.n_steps} steps: {trace_outcome(trace)}"]
    level = ["INFO"] + ["WARN"] * starts.size + ["INFO" if trace.reason == Reason.GOAL else "WARN"]
    order = np.argsort(rows, kind="stable")
    rec.send_columns("events", index(rows[order]),
                     rr.TextLog.columns(text=[text[i] for i in order], level=[level[i] for i in order]),
                     strict=True)


def blueprint(has_reward: bool) -> rrb.Blueprint:
    """The layout: the 2-D scene on the left, the plots stacked on the right.

    Kept small on purpose: every view costs a few KB in each file.
    """
    trail = rrb.VisibleTimeRanges(timeline="frame", start=rrb.TimeRangeBoundary.infinite(),
                                  end=rrb.TimeRangeBoundary.cursor_relative())
    scene_view = rrb.Spatial2DView(origin="world", name="scene", overrides={"world/trail": trail})
    # One plot for state and action: their series share a range (metres, m/s, counts, action index,
    # degrees, cm/s); a second view would add ~9 KB to every file.
    plots = rrb.TimeSeriesView(origin="plots", name="state, action" + (", learned reward" if has_reward else ""))
    return rrb.Blueprint(rrb.Horizontal(scene_view, plots, column_shares=[3, 2]))


# ------------------------------------------------------------------ files
def recording_id(trace: EpisodeTrace) -> str:
    return f"{trace.method}__{trace.dataset}__seed{trace.seed}__{trace.scene}__ped{trace.ped_id}"


def recording_name(trace: EpisodeTrace) -> str:
    """``<method>__<dataset>__seed<k>__<scene>__ped<id>.rrd``."""
    name = recording_id(trace) + ".rrd"
    if not re.fullmatch(r"[A-Za-z0-9_.\-]+", name):
        raise ValueError(f"recording name {name!r} has characters that do not belong in a file name")
    return name


def write_recording(path: Path, scene: Scene, trace: EpisodeTrace, env: EnvConfig, features: FeaturesConfig) -> int:
    """Write one episode as a .rrd file (atomically: temporary file, then rename). Returns its size in bytes.

    Args:
        path: the .rrd file to write.
        scene: the scene the episode ran in (``scene.name == trace.scene``).
        trace: the episode.
        env: the ``env`` params section (agent, pedestrian and goal radii).
        features: the ``features`` params section (risk rings r1/r2, risk levels of a trace without them).
    """
    path = Path(path)
    if scene.name != trace.scene:
        raise ValueError(f"trace of scene {trace.scene!r} cannot be drawn on scene {scene.name!r}")
    env_params = EnvParams.from_config(env, fps=scene.fps)
    levels = trace_risk_levels(scene, trace, features)
    if levels.shape != (trace.frames.size, N_RISK_BINS):
        raise ValueError(f"risk levels must be [{trace.frames.size}, {N_RISK_BINS}], got {levels.shape}")
    index = _Index(trace.frames, scene.fps)
    with atomic_path(path) as tmp:
        rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id(trace), send_properties=True)
        try:
            rec.save(tmp, default_blueprint=blueprint(trace.reward is not None))
            rec.send_recording_name(recording_id(trace))
            log_scene(rec, scene, trace, env_params)
            log_pedestrians(rec, scene, trace, index,
                            near=FULL_RATE_CONTACT_FACTOR * (env_params.agent_radius + env_params.ped_radius))
            log_agent(rec, trace, env_params, index)
            log_risk(rec, levels, features.r1, features.r2, index)
            log_metrics(rec, trace, index)
            log_actions(rec, trace, index)
            log_reward(rec, trace, index)
            log_events(rec, trace, index)
            rec.flush()
        finally:
            # The file sink writes on a background thread: disconnect closes it (footer included)
            # before the rename, and also on failure so the temporary file can be removed.
            rec.disconnect()
        size = tmp.stat().st_size
    return size


def index_row(trace: EpisodeTrace, file: str) -> dict:
    """The recordings-index row of a trace; ``outcome`` in the episodes table's vocabulary (:func:`trace_outcome`)."""
    starts = contact_starts(trace.in_contact)
    return {
        "file": file, "method": trace.method, "dataset": trace.dataset, "seed": int(trace.seed),
        "scene": trace.scene, "ped_id": int(trace.ped_id),
        "outcome": trace_outcome(trace),
        "collided": bool(starts.any()),
        "contact_events": int(starts.sum()),
        "n_steps": trace.n_steps,
    }


def build_index(rows: list[dict], episodes: pd.DataFrame | None) -> pd.DataFrame:
    """The recordings index joined with the matching rows of ``episodes``; collisions, then failures first."""
    index = pd.DataFrame(rows, columns=list(rows[0]) if rows else
                         ["file", *KEYS, "outcome", "collided", "contact_events", "n_steps"])
    if episodes is not None and len(episodes) and len(index):
        keys = [k for k in KEYS if k in episodes.columns]
        # The episodes table is authoritative for what it has (its ``outcome`` is the same word).
        extra = [c for c in episodes.columns if c not in keys and c not in ("file", "bytes")]
        if keys and extra:
            index = index.drop(columns=[c for c in extra if c in index.columns])
            ep = episodes[keys + extra].copy()
            for k in keys:
                ep[k] = ep[k].astype(index[k].dtype)
            if ep.duplicated(keys).any():
                raise ValueError(f"episodes table has duplicate rows for keys {keys}")
            index = index.merge(ep, on=keys, how="left", validate="one_to_one")
    if len(index):
        index["_fail"] = index["outcome"] != "success"
        index["collided"] = index["collided"].astype(bool)
        index = index.sort_values(["collided", "_fail", "contact_events", "method", "dataset", "seed", "scene",
                                   "ped_id"], ascending=[False, False, False, True, True, True, True, True],
                                  kind="stable").drop(columns="_fail").reset_index(drop=True)
    return index


def write_recordings(out_dir: Path, traces: list[EpisodeTrace], scenes: dict[str, Scene],
                     episodes: pd.DataFrame | None, env: EnvConfig, features: FeaturesConfig) -> pd.DataFrame:
    """One .rrd per trace in ``out_dir`` plus ``out_dir/index.parquet``; returns the index.

    ``env`` and ``features`` are the params sections :func:`write_recording` reads.

    The folder is built beside ``out_dir`` and renamed into place only when every file and the
    index are written, so a failure leaves ``out_dir`` as it was.
    """
    out_dir = Path(out_dir)
    names = [recording_name(t) for t in traces]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"two traces map to the same recording: {dup[:3]}")
    missing = sorted({t.scene for t in traces} - set(scenes))
    if missing:
        raise ValueError(f"no scene given for {missing}")
    with atomic_dir(out_dir) as tmp:
        rows = []
        for trace, name in zip(traces, names):
            size = write_recording(tmp / name, scenes[trace.scene], trace, env, features)
            rows.append({**index_row(trace, name), "bytes": size})
        index = build_index(rows, episodes)
        with atomic_path(RecordingsFolder(tmp).index_path) as p:
            index.to_parquet(p, index=False)
    return index
