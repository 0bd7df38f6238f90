"""Batched, deterministic replay environment (docs/method.md §2).

B episodes advance in lock-step. Episode b replaces pedestrian column ``col[b]`` of a
:class:`~socialnav.data.scene.Scene` by the agent at that pedestrian's first frame; the
other pedestrians are replayed from the data and do not react. The environment is a set
of pure functions over a struct-of-arrays :class:`EnvState`:

    state, obs = reset(scene, cols, params)
    state, obs = step(scene, state, actions, params)        # actions [B] in [0, 35)
    state, obs = step_ground_truth(scene, state, params)    # the replaced pedestrian's own motion

Every function works on all B episodes at once; nothing loops over episodes or pedestrians.

Terminal states are absorbing: a finished episode no longer moves, its step counter stops,
and its state carries the ``at_goal`` / ``collided`` bits that the features and the SVF
count (docs/method.md §4). ``reason`` says why each episode ended (:class:`Reason`).

Control interval. A policy decides every ``control_every`` = k frames: :func:`step_decision`
applies the action at the decision and keeps course and speed for the next k − 1 frames,
checking contacts and the goal every frame (an episode that ends mid-interval is absorbed
there). After a decision step ``prev_heading`` is the heading at the previous decision, so
the orientation-change feature measures the turn over one decision interval for the agent
and the expert alike (:func:`step_ground_truth_decision`). Counting (SVF) and rewards run at
decision instants; an episode of H_p frames has ``ceil(H_p / k)`` decisions
(:func:`decision_horizons`). ``state.t`` and ``state.horizon`` stay in frames.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from enum import IntEnum
from typing import Any, cast

import numpy as np

from socialnav.config import EnvConfig
from socialnav.data.scene import Scene
from socialnav.env import kernels
from socialnav.env.actions import N_ACTIONS, ActionTable

SPEED_EPS = 1e-6  # m/s: below this a pedestrian stands still (heading is held)
DECIDE_ON = ("interval", "new_high", "any_change")   # env.decide_on: see socialnav.features.core.RiskEvents


class Reason(IntEnum):
    """Why an episode ended (0 while it runs)."""

    RUNNING = 0
    GOAL = 1
    COLLISION = 2
    TIMEOUT = 3


@dataclass(frozen=True)
class EnvParams:
    """Constants of the environment, in SI units (built from :class:`EnvConfig`)."""

    dt: float
    v_max: float
    agent_radius: float
    ped_radius: float
    goal_radius: float
    horizon_factor: float
    init_motion: str
    terminate_on_collision: bool
    actions: ActionTable
    control_every: int = 1    # frames per policy decision (the action is held in between)
    decide_on: str = "interval"   # also decide at once on a risk event: interval (never) | new_high | any_change

    @classmethod
    def from_config(cls, cfg: EnvConfig, fps: float, **overrides: object) -> EnvParams:
        """The constants of ``cfg`` for a scene of ``fps`` frames per second (``dt = 1 / fps``; ``scene.fps``)."""
        values: dict[str, Any] = dict(
            dt=1.0 / fps, v_max=cfg.v_max, agent_radius=cfg.agent_radius, ped_radius=cfg.ped_radius,
            goal_radius=cfg.goal_radius, horizon_factor=cfg.horizon_factor, init_motion=cfg.init_motion,
            terminate_on_collision=cfg.terminate_on_collision,
            actions=ActionTable.from_deltas(cfg.heading_deltas_deg, cfg.speed_deltas),
            control_every=cfg.control_every, decide_on=cfg.decide_on,
        )
        values.update(overrides)
        return cls(**values)


@dataclass(frozen=True)
class EnvState:
    """All B episodes. Positions m, headings rad (CCW from +x), speeds m/s; every field ``[B]`` or ``[B, 2]``."""

    col: np.ndarray           # int64 replaced pedestrian's column in the scene
    frame: np.ndarray         # int64 current local scene frame
    t: np.ndarray             # int64 steps taken in this episode
    horizon: np.ndarray       # int64 H_p: truncation step
    pos: np.ndarray           # float64 [B, 2]
    heading: np.ndarray       # float64
    prev_heading: np.ndarray  # float64 heading before the last step (orientation-change feature)
    speed: np.ndarray         # float64
    goal: np.ndarray          # float64 [B, 2]
    done: np.ndarray          # bool: terminal or truncated (absorbing)
    reason: np.ndarray        # int8 Reason
    at_goal: np.ndarray       # bool terminal bit: ended at the goal
    collided: np.ndarray      # bool terminal bit: ended by a collision
    in_contact: np.ndarray    # bool: overlapping a pedestrian now
    contacts: np.ndarray      # int64 distinct contact events so far
    ever_collided: np.ndarray  # bool: at least one contact so far

    @property
    def batch(self) -> int:
        return self.col.shape[0]

    @property
    def velocity(self) -> np.ndarray:
        return self.speed[:, None] * np.stack([np.cos(self.heading), np.sin(self.heading)], axis=1)


@dataclass(frozen=True)
class Observation:
    """What a controller or feature extractor sees; pedestrians padded to the scene's peak concurrency K."""

    pos: np.ndarray           # float64 [B, 2]
    heading: np.ndarray       # float64 [B]
    prev_heading: np.ndarray  # float64 [B]
    speed: np.ndarray         # float64 [B]
    goal: np.ndarray          # float64 [B, 2]
    ped_pos: np.ndarray       # float32 [B, K, 2]
    ped_vel: np.ndarray       # float32 [B, K, 2]
    ped_mask: np.ndarray      # bool [B, K]: a real pedestrian (present, not the replaced one)
    ped_rel: np.ndarray       # float32 [B, K, 2]: pedestrian minus agent position, m
    ped_d2: np.ndarray        # float32 [B, K]: squared distance, m^2 (inf where not a real pedestrian)
    at_goal: np.ndarray       # bool [B] terminal bit
    collided: np.ndarray      # bool [B] terminal bit
    done: np.ndarray          # bool [B]

    @property
    def batch(self) -> int:
        return self.pos.shape[0]

    @property
    def velocity(self) -> np.ndarray:
        return self.speed[:, None] * np.stack([np.cos(self.heading), np.sin(self.heading)], axis=1)


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Wrap radians to (-pi, pi]: the one angle wrap of the project (env, features, metrics, recordings)."""
    w = np.mod(a + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def horizons(scene: Scene, cols: np.ndarray, horizon_factor: float) -> np.ndarray:
    """H_p = ceil(factor · T_p) steps, T_p = the pedestrian's own number of steps (last − first)."""
    steps = (scene.last[cols] - scene.first[cols]).astype(np.float64)
    return np.maximum(np.ceil(horizon_factor * steps - 1e-9), 1).astype(np.int64)


def decision_horizons(horizon_frames: np.ndarray, control_every: int) -> np.ndarray:
    """Decisions per episode: ``ceil(H_p / k)`` (the SVF counts this many states per episode)."""
    h = np.asarray(horizon_frames, np.int64)
    return -(-h // int(control_every))


def decisions_taken(frames: np.ndarray, control_every: int) -> np.ndarray:
    """Decision instants reached after ``frames`` frames: ``ceil(t / k)`` (an episode absorbed mid-interval
    has reached the next decision instant)."""
    return -(-np.asarray(frames, np.int64) // int(control_every))


def _check_cols(scene: Scene, cols: np.ndarray) -> np.ndarray:
    cols = np.asarray(cols)
    if cols.ndim != 1 or cols.size == 0:
        raise ValueError(f"expected a non-empty 1-D array of pedestrian columns, got shape {cols.shape}")
    if not np.issubdtype(cols.dtype, np.integer):
        raise ValueError(f"pedestrian columns must be integers, got {cols.dtype}")
    if cols.min() < 0 or cols.max() >= scene.n_peds:
        raise ValueError(f"pedestrian columns must lie in [0, {scene.n_peds}) for scene {scene.name}")
    return cols.astype(np.int64)


def neighbours(scene: Scene, frame: np.ndarray, col: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pedestrians on screen at each episode's frame, without the replaced one.

    Returns ``ped_pos [B, K, 2]``, ``ped_vel [B, K, 2]`` (float32) and ``mask [B, K]``.
    Frames past the end of the scene hold nobody. One contiguous row gather per array.
    """
    fr = np.minimum(frame, scene.n_frames)                          # n_frames = the appended empty frame
    slots = scene.frame_slots_padded[fr]                             # [B, K]
    mask = (slots >= 0) & (slots != col[:, None])
    return scene.frame_pos[fr], scene.frame_vel[fr], mask


def make_observation(pos, heading, prev_heading, speed, goal, ped_pos, ped_vel, ped_mask,
                     at_goal=None, collided=None, done=None) -> Observation:
    """An Observation from agent arrays ``[B]``/``[B, 2]`` and pedestrian arrays ``[B, K, ...]``."""
    pos = np.asarray(pos, np.float64)
    B = pos.shape[0]
    ped_pos = np.asarray(ped_pos, np.float32)
    mask = np.asarray(ped_mask, bool)
    rel = ped_pos - pos.astype(np.float32)[:, None, :]
    d2 = np.where(mask, rel[..., 0] * rel[..., 0] + rel[..., 1] * rel[..., 1], np.float32(np.inf))
    no = np.zeros(B, bool)
    return Observation(pos=pos, heading=np.asarray(heading, np.float64), prev_heading=np.asarray(prev_heading,
                       np.float64), speed=np.asarray(speed, np.float64), goal=np.asarray(goal, np.float64),
                       ped_pos=ped_pos, ped_vel=np.asarray(ped_vel, np.float32), ped_mask=mask, ped_rel=rel,
                       ped_d2=d2, at_goal=no if at_goal is None else at_goal,
                       collided=no if collided is None else collided, done=no if done is None else done)


def _observe(scene: Scene, s: EnvState) -> Observation:
    """The observation of ``s``: :func:`neighbours` and :func:`make_observation` in one compiled pass (the same
    arrays, bit for bit)."""
    ped_pos, ped_vel, mask, rel, d2 = kernels.observe(scene, s.frame, s.col, s.pos)
    return Observation(pos=s.pos, heading=s.heading, prev_heading=s.prev_heading, speed=s.speed, goal=s.goal,
                       ped_pos=ped_pos, ped_vel=ped_vel, ped_mask=mask, ped_rel=rel, ped_d2=d2, at_goal=s.at_goal,
                       collided=s.collided, done=s.done)


def in_contact(obs: Observation, params: EnvParams) -> np.ndarray:
    """``[B]`` bool: the agent disc overlaps a pedestrian disc (centre distance < r_a + r_p)."""
    r = params.agent_radius + params.ped_radius
    return cast(np.ndarray, (obs.ped_d2 < r * r).any(axis=1))


def contact_starts(contact: np.ndarray, before: np.ndarray | None = None) -> np.ndarray:
    """Where a contact event starts (rising edges): ``contact & ~before``, bool, the shape of ``contact``.

    ``before`` is the contact flag of the state just before each one. By default ``contact`` is
    the per-state series of one episode and ``before`` its previous row (nothing before row 0),
    so a contact at the reset state counts as an event. A distinct contact event is one
    maximal run of overlapping states: the environment counts them, the metrics and the
    recordings show them, all with this function.
    """
    contact = np.asarray(contact, bool)
    if before is None:
        before = np.zeros_like(contact)
        before[1:] = contact[:-1]
    return contact & ~np.asarray(before, bool)


def ground_truth_motion(scene: Scene, cols: np.ndarray, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The replaced pedestrian's position ``[..., B, 2]``, heading and speed ``[..., B]`` at each frame (clamped
    to its span); ``frame`` ``[B]`` or ``[k, B]`` (k frames of each episode).

    Heading is the direction of motion; the caller holds it where the speed is ~0.
    """
    f = np.clip(frame, scene.first[cols], scene.last[cols])
    pos = scene.positions[f, cols].astype(np.float64)
    vel = scene.velocities[f, cols].astype(np.float64)
    speed = np.hypot(vel[..., 0], vel[..., 1])
    heading = np.arctan2(vel[..., 1], vel[..., 0])
    return pos, heading, speed


def reset(
    scene: Scene,
    cols: np.ndarray,
    params: EnvParams,
    *,
    frame: np.ndarray | None = None,
    pos: np.ndarray | None = None,
    heading: np.ndarray | None = None,
    speed: np.ndarray | None = None,
    goal: np.ndarray | None = None,
    horizon: np.ndarray | None = None,
) -> tuple[EnvState, Observation]:
    """Start one episode per column (docs/method.md §2 "Reset").

    By default the agent takes pedestrian ``cols[b]``'s first frame and position, its goal is
    the pedestrian's final position, its heading and speed the pedestrian's initial motion
    (``init_motion: pedestrian``; a pedestrian at rest faces its goal) or rest, and its
    horizon H_p. Every default can be overridden per episode (drift evaluation resets the
    agent to the ground truth at every segment start).
    """
    cols = _check_cols(scene, cols)
    B = cols.size
    f = scene.first[cols].copy() if frame is None else np.asarray(frame, np.int64)
    gt_pos, gt_heading, gt_speed = ground_truth_motion(scene, cols, f)
    p = gt_pos if pos is None else np.asarray(pos, np.float64)
    g = scene.goals(cols) if goal is None else np.asarray(goal, np.float64)
    if heading is None:
        to_goal = np.arctan2(g[:, 1] - p[:, 1], g[:, 0] - p[:, 0])
        heading = np.where(gt_speed > SPEED_EPS, gt_heading, to_goal)
    if speed is None:
        speed = np.minimum(gt_speed, params.v_max) if params.init_motion == "pedestrian" else np.zeros(B)
    H = horizons(scene, cols, params.horizon_factor) if horizon is None else np.asarray(horizon, np.int64)
    for name, arr, shape in (("frame", f, (B,)), ("pos", p, (B, 2)), ("goal", g, (B, 2)), ("horizon", H, (B,)),
                             ("heading", np.asarray(heading), (B,)), ("speed", np.asarray(speed), (B,))):
        if arr.shape != shape:
            raise ValueError(f"reset: {name} must have shape {shape}, got {arr.shape}")
    heading = wrap_angle(np.asarray(heading, np.float64))
    zeros_b = np.zeros(B, bool)
    s = EnvState(col=cols, frame=f, t=np.zeros(B, np.int64), horizon=H, pos=p.copy(), heading=heading,
                 prev_heading=heading.copy(), speed=np.asarray(speed, np.float64).copy(), goal=g.copy(),
                 done=zeros_b, reason=np.zeros(B, np.int8), at_goal=zeros_b, collided=zeros_b,
                 in_contact=zeros_b, contacts=np.zeros(B, np.int64), ever_collided=zeros_b)
    obs = _observe(scene, s)
    contact = in_contact(obs, params)
    s = replace(s, in_contact=contact, contacts=contact.astype(np.int64), ever_collided=contact)
    return s, replace(obs, done=s.done)


@dataclass(frozen=True)
class HeldMotion:
    """Where each episode would be at frames f + 1 … f + k of a step if nothing ended it (f = the state's frame)."""

    pos: np.ndarray       # float64 [k, B, 2], inside the scene bounds
    heading: np.ndarray   # float64 [k, B]
    speed: np.ndarray     # float64 [k, B]
    stride: np.ndarray    # float64 [B]: no frame moves an agent farther than this, m

    @property
    def k(self) -> int:
        return self.heading.shape[0]


HeldEvents = Callable[[Scene, EnvState, HeldMotion], np.ndarray]
"""``events(scene, state, motion) -> bool [k − 1, B]``: the held frames f + 1 … f + k − 1 at which each episode's
decision ends early, so that the policy decides again there (``env.decide_on``;
``socialnav.features.core.RiskEvents``)."""


# The fields of an Observation that come from the scene (the rest are the agent's state).
_PEDESTRIAN_FIELDS = ("ped_pos", "ped_vel", "ped_mask", "ped_rel", "ped_d2")
# A held frame's contact test skips a pedestrian only when it is provably out of reach; this absorbs the
# float32 rounding of positions (~1e-5 m at 100 m from the origin).
_REACH_MARGIN = 1e-3   # m


def _held_contacts(scene: Scene, s: EnvState, frames: HeldMotion, idx: np.ndarray, params: EnvParams) -> np.ndarray:
    """``[k − 1, B]`` bool: the agent of episode ``idx`` overlaps a pedestrian at the held frame f + j, j < k.

    ``frames``: the agents' motion over f + 1 … f + k (f = ``s.frame``). Exactly the test of
    :func:`in_contact` (float32 distances, < r_a + r_p), compiled (``socialnav.env.kernels.held_contacts``),
    for the few pedestrians that can be reached rather than everyone on screen at every frame: a pedestrian at
    distance d from the agent's position at f + k, on screen then (or at its last frame, if it leaves inside
    the interval), cannot touch the agent at a held frame when d ≥ r + (k − 1)·(its largest one-frame step +
    the agent's).
    """
    k, B = frames.pos.shape[:2]
    if idx.size == 0 or k == 1:
        return np.zeros((k - 1, B), bool)
    return kernels.held_contacts(scene, idx, s.frame[idx], s.col[idx], frames.stride[idx], frames.pos,
                                 params.agent_radius + params.ped_radius, _REACH_MARGIN, B)


def _advance(scene: Scene, s: EnvState, frames: HeldMotion, params: EnvParams,
             terminate_on_collision: bool, events: HeldEvents | None = None) -> tuple[EnvState, Observation]:
    """Move every running episode through frames f + 1 … f + k and absorb it at its first terminal frame: the
    compiled step (:func:`socialnav.env.kernels.advance`, one episode at a time) when ``events`` is None or
    compiled (``events.compiled``: the event rule's constants, as :class:`socialnav.features.core.RiskEvents`
    gives them), otherwise :func:`_advance_arrays`. Both give the same bits."""
    compiled = None if events is None else getattr(events, "compiled", None)
    if events is not None and compiled is None:
        return _advance_arrays(scene, s, frames, params, terminate_on_collision, events)
    (frame, t, pos, heading, speed, done, reason, at_goal, collided, contact, contacts, ever, ped_pos, ped_vel,
     mask, rel, d2) = kernels.advance(
        scene, tuple(getattr(s, f) for f in EnvState.__dataclass_fields__),
        (frames.pos, frames.heading, frames.speed, frames.stride), params.goal_radius ** 2,
        params.agent_radius + params.ped_radius, terminate_on_collision, compiled, _REACH_MARGIN)
    new = EnvState(col=s.col, frame=frame, t=t, horizon=s.horizon, pos=pos, heading=heading, prev_heading=s.heading,
                   speed=speed, goal=s.goal, done=done, reason=reason, at_goal=at_goal, collided=collided,
                   in_contact=contact, contacts=contacts, ever_collided=ever)
    return new, Observation(pos=pos, heading=heading, prev_heading=s.heading, speed=speed, goal=s.goal,
                            ped_pos=ped_pos, ped_vel=ped_vel, ped_mask=mask, ped_rel=rel, ped_d2=d2, at_goal=at_goal,
                            collided=collided, done=done)


def _advance_arrays(scene: Scene, s: EnvState, frames: HeldMotion, params: EnvParams,
                    terminate_on_collision: bool, events: HeldEvents | None = None) -> tuple[EnvState, Observation]:
    """Move every running episode through frames f + 1 … f + k and absorb it at its first terminal frame.

    ``frames``: where each running episode would be at each frame. Contacts, the goal and the horizon
    are checked at every frame (the held frames with :func:`_held_contacts`, the last one with the
    observation that is returned); an episode that ends at frame j stays there. The result is exactly
    that of k one-frame steps. ``events`` (when given) end a decision early, at a held frame where
    the policy must decide again: the step stops there, the episode goes on. Finished episodes do
    not move.
    """
    pos, heading, speed, k = frames.pos, frames.heading, frames.speed, frames.k
    B = s.batch
    alive = ~s.done
    every = bool(alive.all())
    g2 = params.goal_radius ** 2
    cols = np.arange(B)

    def moved(end: np.ndarray) -> EnvState:
        last = np.maximum(end - 1, 0)
        p, h, v = pos[last, cols], heading[last, cols], speed[last, cols]
        if not every:
            p, h, v = np.where(alive[:, None], p, s.pos), np.where(alive, h, s.heading), np.where(alive, v, s.speed)
        return replace(s, pos=p, heading=h, prev_heading=s.heading, speed=v, frame=s.frame + end, t=s.t + end)

    end = np.where(alive, k, 0)                   # frames each episode moves
    new = moved(end)
    obs = _observe(scene, new)                    # at f + k: the result of every episode that does not stop earlier
    early = np.zeros((k - 1, B), bool)            # contact at the held frames f + 1 … f + k − 1
    if k > 1:
        early = _held_contacts(scene, s, frames, cols if every else np.flatnonzero(alive), params)
        dg = pos[:-1] - s.goal
        ends = (np.einsum("jbc,jbc->jb", dg, dg) <= g2) | (s.t + np.arange(1, k)[:, None] >= s.horizon)
        if terminate_on_collision:
            ends |= early
        if events is not None:
            ends |= events(scene, s, frames)
        ends &= alive
        stopped = ends.any(axis=0)
        if stopped.any():
            end = np.where(stopped, ends.argmax(axis=0) + 1, end)
            new = moved(end)
            # Their observation at the frame they stopped (the pedestrian arrays are this call's own).
            rows = np.flatnonzero(stopped)
            _, there = take(scene, new, rows)
            for name in _PEDESTRIAN_FIELDS:
                getattr(obs, name)[rows] = getattr(there, name)
            obs = replace(obs, pos=new.pos, heading=new.heading, speed=new.speed)
    contact = in_contact(obs, params) & alive
    dg = new.pos - new.goal
    reached = (np.einsum("bc,bc->b", dg, dg) <= g2) & alive
    collided = contact & terminate_on_collision
    at_goal = reached & ~collided
    truncated = alive & ~collided & ~at_goal & (new.t >= new.horizon)
    # Contact events (rising edges) over the frames an episode moved: the held ones, then its last one.
    before = np.concatenate([s.in_contact[None], early])                               # [k, B]: frames 0 … k − 1
    held = np.arange(1, k)[:, None] < end                                              # [k − 1, B]
    events = (contact_starts(early, before[:-1]) & held).sum(axis=0)
    events += contact_starts(contact, before[np.maximum(end - 1, 0), cols])
    reason = np.where(at_goal, Reason.GOAL, np.where(collided, Reason.COLLISION,
                      np.where(truncated, Reason.TIMEOUT, s.reason))).astype(np.int8)
    new = replace(
        new,
        done=s.done | collided | at_goal | truncated,
        reason=reason,
        at_goal=s.at_goal | at_goal,
        collided=s.collided | collided,
        in_contact=np.where(alive, contact, s.in_contact),
        contacts=s.contacts + events,
        ever_collided=s.ever_collided | contact | (early & held).any(axis=0),
    )
    obs = replace(obs, at_goal=new.at_goal, collided=new.collided, done=new.done)
    return new, obs


def take(scene: Scene, s: EnvState, idx: np.ndarray) -> tuple[EnvState, Observation]:
    """The sub-batch ``idx`` of a state (and its observation): rollouts drop finished episodes with it."""
    sub = EnvState(**{name: getattr(s, name)[idx] for name in EnvState.__dataclass_fields__})
    return sub, _observe(scene, sub)


def check_actions(actions: np.ndarray, batch: int) -> np.ndarray:
    """Validate an action batch: shape ``[B]``, integers in [0, 35)."""
    a = np.asarray(actions)
    if a.shape != (batch,):
        raise ValueError(f"actions must have shape ({batch},), got {a.shape}")
    if not np.issubdtype(a.dtype, np.integer):
        raise ValueError(f"actions must be integers, got dtype {a.dtype}")
    if a.size and (a.min() < 0 or a.max() >= N_ACTIONS):
        raise ValueError(f"actions must lie in [0, {N_ACTIONS}), got range [{a.min()}, {a.max()}]")
    return a


def _held_motion(scene: Scene, s: EnvState, actions: np.ndarray, params: EnvParams, frames: int) -> HeldMotion:
    """``actions`` at the first frame, then the keep action, for ``frames`` frames.

    h ← wrap(h + Δh), v ← clip(v + Δv, 0, v_max), p ← clip(p + v·dt·(cos h, sin h)) to the scene
    bounds, frame after frame: the float operations of one-frame steps, compiled
    (:func:`socialnav.env.kernels.held_motion`).
    """
    table = params.actions
    pos, heading, speed, stride = kernels.held_motion(s.pos, s.heading, s.speed, actions, table.dh, table.dv,
                                                      table.keep, params.v_max, params.dt, scene.bounds, frames)
    return HeldMotion(pos, heading, speed, stride)


def held_motion(scene: Scene, s: EnvState, actions: np.ndarray, params: EnvParams, frames: int) -> HeldMotion:
    """Where every episode would be at frames f + 1 … f + ``frames`` with ``actions`` applied, then held (nothing
    ending it): the positions :func:`step_decision` moves through, bit for bit."""
    return _held_motion(scene, s, check_actions(actions, s.batch), params, int(frames))


def step(scene: Scene, s: EnvState, actions: np.ndarray, params: EnvParams,
         terminate_on_collision: bool | None = None) -> tuple[EnvState, Observation]:
    """Apply one action per episode: h ← wrap(h + Δh), v ← clip(v + Δv, 0, v_max), p ← p + v·dt·(cos h, sin h)."""
    a = check_actions(actions, s.batch)
    toc = params.terminate_on_collision if terminate_on_collision is None else terminate_on_collision
    return _advance(scene, s, _held_motion(scene, s, a, params, 1), params, toc)


def _ground_truth_frames(scene: Scene, s: EnvState, frames: int) -> HeldMotion:
    """The replaced pedestrians' own motion at frames f + 1 … f + k: positions (clipped to the bounds),
    heading (direction of motion, held while it stands still) and speed."""
    xmin, ymin, xmax, ymax = scene.bounds
    at = s.frame[None] + np.arange(1, frames + 1)[:, None]
    pos, heading, speed = ground_truth_motion(scene, s.col, at)
    moving = speed > SPEED_EPS
    # Heading held while standing: the last frame (or the state before the step) with a motion.
    last = np.maximum.accumulate(np.where(moving, np.arange(frames)[:, None], -1), axis=0)
    heading = np.where(last >= 0, np.take_along_axis(heading, np.maximum(last, 0), axis=0), s.heading[None])
    return HeldMotion(np.clip(pos, [xmin, ymin], [xmax, ymax]), heading, speed, scene.step_max[s.col])


def step_ground_truth(scene: Scene, s: EnvState, params: EnvParams) -> tuple[EnvState, Observation]:
    """Move every agent exactly as its replaced pedestrian moved (demonstrations; docs/method.md §4).

    Heading is the pedestrian's direction of motion, held while it stands still. Contacts
    are counted but never terminate a demonstration: the data is what it is.
    """
    return _advance(scene, s, _ground_truth_frames(scene, s, 1), params, terminate_on_collision=False)


def step_decision(scene: Scene, s: EnvState, actions: np.ndarray, params: EnvParams,
                  terminate_on_collision: bool | None = None,
                  events: HeldEvents | None = None) -> tuple[EnvState, Observation]:
    """One policy decision: ``actions`` at the first frame, then course and speed kept for k − 1 frames.

    All k frames in one call: the held motion in closed form, contacts and the goal checked every
    frame, an episode that ends inside the interval absorbed where it ended; bit-identical to k
    one-frame :func:`step` calls. ``prev_heading`` is the heading at the decision. ``events`` (the
    feature set's, for ``env.decide_on`` other than interval) end the decision at the first held
    frame where the policy must decide again. With ``control_every`` = 1 this is :func:`step`.
    """
    a = check_actions(actions, s.batch)
    toc = params.terminate_on_collision if terminate_on_collision is None else terminate_on_collision
    return _advance(scene, s, _held_motion(scene, s, a, params, params.control_every), params, toc, events)


def step_ground_truth_decision(scene: Scene, s: EnvState, params: EnvParams,
                               events: HeldEvents | None = None) -> tuple[EnvState, Observation]:
    """k frames of the replaced pedestrian's own motion: the demonstration seen at decision instants (and at the
    ``events``, as the agent's)."""
    return _advance(scene, s, _ground_truth_frames(scene, s, params.control_every), params,
                    terminate_on_collision=False, events=events)


def ground_truth_contacts(scene: Scene, cols: np.ndarray, params: EnvParams) -> np.ndarray:
    """``[B]`` bool: pedestrian ``cols[b]``'s own motion, replayed as the agent among the others, touches another
    disc (centre distance below ``agent_radius + ped_radius``) at some frame of its episode: the ground_truth
    baseline's ``collided`` of the same episode. All episodes run in lock-step, finished ones dropped."""
    state, _ = reset(scene, cols, params)
    touched = np.zeros(state.batch, bool)
    alive = np.arange(state.batch)
    while True:
        finished = state.done
        touched[alive] = state.ever_collided
        if finished.all():
            return touched
        if finished.any():
            keep = np.flatnonzero(~finished)
            state, _ = take(scene, state, keep)
            alive = alive[keep]
        state, _ = step_ground_truth_decision(scene, state, params)


def action_for_motion(s: EnvState, heading: np.ndarray, speed: np.ndarray, params: EnvParams) -> np.ndarray:
    """The action whose next heading and speed come closest to the wanted ones (``[B]`` int64).

    Controllers that think in velocities (potential field, social force, ORCA, straight to
    goal) act through this, so every method has the same body and dynamics. Heading
    error is weighted by the distance the agent covers per step, so both terms are metres.
    """
    dh = wrap_angle(heading[:, None] - (s.heading[:, None] + params.actions.dh[None, :]))   # [B, 35]
    v_next = np.clip(s.speed[:, None] + params.actions.dv[None, :], 0.0, params.v_max)
    # Positional error after one step between wanted and achieved displacement (law of cosines).
    want = np.clip(speed, 0.0, params.v_max)[:, None]
    err = want ** 2 + v_next ** 2 - 2 * want * v_next * np.cos(dh)
    # Tie-break on heading error so a stationary agent still turns towards the wanted heading.
    err = err + 1e-6 * np.abs(dh)
    return np.argmin(err, axis=1).astype(np.int64)


__all__ = [
    "EnvParams", "EnvState", "Observation", "Reason", "reset", "step", "step_ground_truth", "neighbours",
    "horizons", "make_observation", "take", "wrap_angle", "in_contact", "contact_starts", "check_actions",
    "action_for_motion", "ground_truth_motion", "step_decision", "step_ground_truth_decision", "decision_horizons",
    "decisions_taken", "ground_truth_contacts", "HeldMotion", "HeldEvents", "DECIDE_ON", "held_motion",
]
