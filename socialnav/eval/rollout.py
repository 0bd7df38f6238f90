"""Evaluation rollouts (docs/method.md §6): one deterministic episode per evaluation pedestrian, and drift.

All episodes of a scene run in lock-step; an episode leaves the batch as soon as it ends
(``env.replay.take``, as ``socialnav.demos.svf.collect_states`` does). Collisions are counted
and never end an episode (``terminate_on_collision=False``), so every episode ends at its goal
or at its horizon H_p. Per-step arrays are written into preallocated ``[H_max + 1, B]``
buffers and cut into one :class:`~socialnav.eval.trace.EpisodeTrace` per episode.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from tqdm import tqdm

from socialnav.config import FeaturesConfig
from socialnav.control.base import Controller
from socialnav.data.scene import Scene
from socialnav.env.crowd import CrowdParams, ReactiveCrowd
from socialnav.env.replay import (
    EnvParams,
    EnvState,
    Observation,
    contact_starts,
    ground_truth_motion,
    held_motion,
    horizons,
    in_contact,
    make_observation,
    reset,
    step,
    step_decision,
    step_ground_truth,
    take,
)
from socialnav.eval.shared import blame, time_to_collision
from socialnav.eval.trace import EpisodeTrace
from socialnav.features.core import N_RISK_BINS, risk_levels


def _advance(scene: Scene, controller: Controller, state: EnvState, obs: Observation, env: EnvParams,
             features: np.ndarray | None) -> tuple[EnvState, Observation, np.ndarray]:
    """One evaluation step of every episode; returns the new state, observation and the actions."""
    if controller.replays_ground_truth:
        new, new_obs = step_ground_truth(scene, state, env)
        return new, new_obs, np.full(state.batch, -1, np.int64)
    actions = controller.act(obs, state, features=features)
    new, new_obs = step(scene, state, actions, env, terminate_on_collision=False)
    return new, new_obs, actions


def _seen(scene: Scene, crowd: ReactiveCrowd, s: EnvState) -> Observation:
    """The observation of ``s`` with the pedestrians where the reactive crowd has them (recording + offset)."""
    ped_pos, ped_vel, mask, offset, dodge = crowd.on_screen(scene, s.frame, s.col)
    return make_observation(s.pos, s.heading, s.prev_heading, s.speed, s.goal, ped_pos + offset, ped_vel + dodge,
                            mask, s.at_goal, s.collided, s.done)


def _recount(s: EnvState, before: EnvState | None, obs: Observation, env: EnvParams) -> EnvState:
    """``s`` with its contacts counted against the pedestrians of ``obs`` (the environment counted the replayed
    ones); ``before``: the state it was stepped from (None at the reset). Contacts end no evaluation episode."""
    contact = in_contact(obs, env)
    if before is None:
        return replace(s, in_contact=contact, contacts=contact.astype(np.int64), ever_collided=contact)
    return replace(s, in_contact=contact, contacts=before.contacts + contact_starts(contact, before.in_contact),
                   ever_collided=before.ever_collided | contact)


def rollout_scene(scene: Scene, cols: np.ndarray, controller: Controller, env: EnvParams, cfg: FeaturesConfig,
                  *, method: str, seed: int, dataset: str, record_risk: bool = True,
                  progress: bool = False, crowd: CrowdParams | None = None) -> list[EpisodeTrace]:
    """Evaluate ``controller`` on one episode per pedestrian column; one trace per column (same order).

    ``crowd``: None replays the pedestrians (the default); otherwise they react to the agent
    (:mod:`socialnav.env.crowd`, one frame at a time): the controller, the contacts and the trace see
    them where the crowd has them, and each trace's ``extras`` carry what the shared metrics need of
    them (``ttc [n + 1]`` s, the smallest time to collision of each state, and ``agent_caused [n + 1]``,
    the blame of a contact starting there; :func:`socialnav.eval.shared.shared_metrics`). Every trace's
    ``extras`` carry ``near [n + 1]``: how many pedestrians were within ``r2`` of the agent at each state, as the
    agent saw them (:func:`socialnav.eval.metrics.failure_metrics`).
    """
    state, obs = reset(scene, np.asarray(cols), env)
    reactive = None if crowd is None else ReactiveCrowd.start(scene, state.batch)
    if reactive is not None:
        obs = _seen(scene, reactive, state)
        state = _recount(state, None, obs, env)
    controller.reset(scene, state)
    fs = controller.feature_set
    B = state.batch
    T = int(state.horizon.max())
    frames = np.zeros((T + 1, B), np.int64)
    pos = np.zeros((T + 1, B, 2))
    heading = np.zeros((T + 1, B))
    speed = np.zeros((T + 1, B))
    contact = np.zeros((T + 1, B), bool)
    min_d = np.full((T + 1, B), np.inf)
    near = np.zeros((T + 1, B), np.int16)    # pedestrians within r2 (features.r2) of the agent, per state
    actions = np.full((T, B), -1, np.int64)
    risk = np.zeros((T + 1, B, N_RISK_BINS), np.int8) if record_risk else None
    reward = np.zeros((T + 1, B), np.float32) if controller.has_reward else None
    steps = np.zeros(B, np.int64)
    reason = np.zeros(B, np.int8)
    alive = np.arange(B)
    radius = env.agent_radius + env.ped_radius
    ttc = np.full((T + 1, B), np.inf) if reactive is not None else None
    caused = np.zeros((T + 1, B), bool) if reactive is not None else None

    def record(t: int, s: EnvState, o: Observation) -> np.ndarray | None:
        phi = fs(o) if fs is not None else None
        frames[t, alive] = s.frame
        pos[t, alive] = s.pos
        heading[t, alive] = s.heading
        speed[t, alive] = s.speed
        contact[t, alive] = s.in_contact
        min_d[t, alive] = np.sqrt(o.ped_d2.min(axis=1, initial=np.inf))
        near[t, alive] = (o.ped_d2 < cfg.r2 ** 2).sum(axis=1)
        if risk is not None:
            risk[t, alive] = risk_levels(o, cfg, phi, fs)
        if reward is not None:           # has_reward: a learned controller, which reads its feature set
            assert fs is not None and phi is not None
            reward[t, alive] = controller.reward(fs.states(phi, o))
        if ttc is not None and caused is not None:
            # the crowd's positions are the trace's only: the shared metrics' inputs now
            vel = s.velocity
            t_all = time_to_collision(o.ped_pos.astype(np.float64) - s.pos[:, None],
                                      o.ped_vel.astype(np.float64) - vel[:, None], radius)
            ttc[t, alive] = np.where(o.ped_mask, t_all, np.inf).min(axis=1, initial=np.inf)
            caused[t, alive] = blame(s.pos, vel, o.ped_pos, o.ped_vel, o.ped_mask)[0]
        return phi

    phi = record(0, state, obs)
    bar = tqdm(total=T, desc=f"{method} {scene.name}", unit="step", disable=not progress, leave=False)
    for t in range(T):
        before = state
        if reactive is not None:     # the pedestrians react to where the agent is, as it moves
            assert crowd is not None
            reactive.step(scene, state.frame, state.col, state.pos, env.dt, radius, crowd)
        state, obs, a = _advance(scene, controller, state, obs, env, phi)
        if reactive is not None:
            obs = _seen(scene, reactive, state)
            state = _recount(state, before, obs, env)
        actions[t, alive] = a
        phi = record(t + 1, state, obs)
        bar.update(1)
        finished = state.done
        if finished.any():
            steps[alive[finished]] = state.t[finished]
            reason[alive[finished]] = state.reason[finished]
            keep = np.flatnonzero(~finished)
            if keep.size == 0:
                break
            state, obs = take(scene, state, keep)
            if reactive is not None:
                reactive = reactive.take(keep)
                obs = _seen(scene, reactive, state)
            controller.take(keep)
            alive = alive[keep]
            phi = None if phi is None else phi[keep]
    bar.close()

    horizon = horizons(scene, np.asarray(cols), env.horizon_factor)
    goals = scene.goals(np.asarray(cols))
    traces = []
    for b, col in enumerate(np.asarray(cols).tolist()):   # cutting buffers into records, not a hot path
        n = int(steps[b])
        traces.append(EpisodeTrace(
            method=method, seed=int(seed), dataset=dataset, scene=scene.name, ped_id=int(scene.ped_ids[col]),
            col=int(col), frames=frames[:n + 1, b].copy(), pos=pos[:n + 1, b].copy(),
            heading=heading[:n + 1, b].copy(), speed=speed[:n + 1, b].copy(), goal=goals[b],
            actions=actions[:n, b].copy(), in_contact=contact[:n + 1, b].copy(), min_ped_dist=min_d[:n + 1, b].copy(),
            reason=int(reason[b]), horizon=int(horizon[b]),
            risk_levels=None if risk is None else risk[:n + 1, b].copy(),
            reward=None if reward is None else reward[:n + 1, b].copy(),
            extras={"near": near[:n + 1, b].copy()} | ({} if ttc is None or caused is None else {
                "ttc": ttc[:n + 1, b].copy(), "agent_caused": caused[:n + 1, b].copy()}),
        ))
    return traces


@dataclass(frozen=True)
class Drift:
    """Drift (Eq. 7) for one segment length S_T, per episode ``[B]``: mean and sum over segments (m).

    ``segments [B]`` counts the complete segments of each pedestrian; drift is NaN where there are none.
    """

    segment: int
    mean: np.ndarray
    accumulated: np.ndarray
    segments: np.ndarray


def segment_starts(scene: Scene, cols: np.ndarray, segment: int) -> tuple[np.ndarray, np.ndarray]:
    """Disjoint complete segments of S_T frames of each pedestrian's ground truth.

    Returns ``(episode [M], start_frame [M])``: segment j of episode b starts at
    ``first + j·S_T`` and ends at ``first + (j + 1)·S_T ≤ last``.
    """
    n_seg = (scene.last[cols] - scene.first[cols]) // segment
    episode = np.repeat(np.arange(cols.size), n_seg)
    j = np.arange(episode.size) - np.repeat(np.cumsum(n_seg) - n_seg, n_seg)
    return episode, scene.first[cols][episode] + j * segment


def _follow(scene: Scene, seg_cols: np.ndarray, start: np.ndarray, controller: Controller, env: EnvParams,
            length: int):
    """Run the controller from the ground truth of ``seg_cols`` at frames ``start`` for exactly ``length`` frames,
    towards the ground-truth position ``length`` frames later; yields ``(j, pos [M, 2], gt [M, 2])`` for
    j = 1 … length: the agent's and the ground truth's positions j frames after the start.

    The agent is reset to the ground-truth position, heading and speed (speed capped at v_max), the
    horizon is ``length`` and the goal radius 0, so neither the goal nor a collision ends a segment.
    A controller that decides every k frames and holds in between is stepped decision by decision
    (the held frames' positions in closed form, one observation at the next decision: the same
    numbers as frame by frame).
    """
    denv = replace(env, goal_radius=0.0)
    _, _, gt_speed = ground_truth_motion(scene, seg_cols, start)
    goal, _, _ = ground_truth_motion(scene, seg_cols, start + length)
    state, obs = reset(scene, seg_cols, denv, frame=start, goal=goal, speed=np.minimum(gt_speed, env.v_max),
                       horizon=np.full(seg_cols.size, length, np.int64))
    controller.reset(scene, state)
    every = controller.hold_frames
    t = 0
    while t < length:
        if every is None or controller.replays_ground_truth:
            state, obs, _ = _advance(scene, controller, state, obs, denv, None)
            moved = state.pos[None]
        else:
            n = min(every, length - t)
            actions = controller.act(obs, state)
            moved = held_motion(scene, state, actions, denv, n).pos
            state, obs = step_decision(scene, state, actions, replace(denv, control_every=n),
                                       terminate_on_collision=False)
        for j, pos in enumerate(moved, start=1):
            gt, _, _ = ground_truth_motion(scene, seg_cols, start + t + j)
            yield t + j, pos, gt
        t += len(moved)


def drift(scene: Scene, cols: np.ndarray, controller: Controller, env: EnvParams, segment: int) -> Drift:
    """Drift(S_T) of every episode (docs/method.md §6, Eq. 7), all segments of all episodes in one lock-step batch.

    At each segment start the agent is reset to the ground-truth position, heading and speed
    (speed capped at v_max), the segment's end is the goal and the horizon is S_T. The
    controller runs exactly S_T steps: drift measures how far it wanders from the
    demonstration over a fixed window, so neither the goal nor a collision ends a segment
    (goal radius 0 here). Per segment: mean over t = 1..S_T of ‖p_t − p_t^GT‖.
    """
    cols = np.asarray(cols, np.int64)
    episode, start = segment_starts(scene, cols, segment)
    B = cols.size
    if episode.size == 0:
        nan = np.full(B, np.nan)
        return Drift(segment, nan, nan.copy(), np.zeros(B, np.int64))
    total = np.zeros(episode.size)
    for _, pos, gt in _follow(scene, cols[episode], start, controller, env, segment):
        total += np.hypot(*(pos - gt).T)
    per_segment = total / segment
    n = np.bincount(episode, minlength=B)
    acc = np.bincount(episode, weights=per_segment, minlength=B)
    mean = np.where(n > 0, acc / np.maximum(n, 1), np.nan)
    return Drift(segment, mean, np.where(n > 0, acc, np.nan), n.astype(np.int64))


FORECAST_STEPS = 12        # predicted samples: the prediction literature's 4.8 s (TrajNet++, Social-GAN, Trajectron++)
FORECAST_OBSERVED = 8      # samples those predictors observe first (3.2 s): a window starts after them
FORECAST_HZ = 2.5          # their sample rate (ETH/UCY annotations)


@dataclass(frozen=True)
class Forecast:
    """ADE and FDE at 4.8 s against the replaced human, per episode ``[B]`` (m; NaN where it has no window).

    ``windows [B]`` counts each pedestrian's windows.
    """

    ade: np.ndarray
    fde: np.ndarray
    windows: np.ndarray


def forecast_windows(scene: Scene, cols: np.ndarray, every: int, steps: int = FORECAST_STEPS,
                     observed: int = FORECAST_OBSERVED) -> tuple[np.ndarray, np.ndarray]:
    """Disjoint windows of ``steps`` samples, ``every`` frames apart, of each pedestrian's ground truth, after its
    first ``observed`` samples: ``(episode [M], start_frame [M])``, window j of episode b starting at
    ``first + observed·every + j·steps·every`` and ending at ``start + steps·every ≤ last``."""
    span = steps * every
    begin = scene.first[cols] + observed * every
    n = np.maximum(scene.last[cols] - begin, 0) // span
    episode = np.repeat(np.arange(cols.size), n)
    j = np.arange(episode.size) - np.repeat(np.cumsum(n) - n, n)
    return episode, begin[episode] + j * span


def forecast(scene: Scene, cols: np.ndarray, controller: Controller, env: EnvParams,
             steps: int = FORECAST_STEPS, observed: int = FORECAST_OBSERVED, hz: float = FORECAST_HZ) -> Forecast:
    """ADE/FDE of every episode (docs/method.md §6 "ADE/FDE at 4.8 s"), all windows in one lock-step batch.

    Each window (:func:`forecast_windows`, samples ``every = fps / hz`` frames apart) runs the controller from
    the human's state at its start towards the human's position ``steps`` samples later, as a drift segment
    (:func:`_follow`). ADE: mean over the samples k = 1 … steps of ‖p − p^GT‖ at k·every frames; FDE: at
    the last one. Per episode: the mean over its windows.
    """
    cols = np.asarray(cols, np.int64)
    every = int(round(scene.fps / hz))
    if abs(every * hz - scene.fps) > 1e-6 * scene.fps:
        raise ValueError(f"forecast: scene {scene.name} at {scene.fps} fps has no whole number of frames per "
                         f"{hz} Hz sample")
    episode, start = forecast_windows(scene, cols, every, steps, observed)
    B = cols.size
    n = np.bincount(episode, minlength=B)
    if episode.size == 0:
        nan = np.full(B, np.nan)
        return Forecast(nan, nan.copy(), n.astype(np.int64))
    total = np.zeros(episode.size)
    final = np.zeros(episode.size)
    for j, pos, gt in _follow(scene, cols[episode], start, controller, env, steps * every):
        if j % every == 0:
            final = np.hypot(*(pos - gt).T)
            total += final
    ade = np.bincount(episode, weights=total / steps, minlength=B)
    fde = np.bincount(episode, weights=final, minlength=B)
    ok = n > 0
    return Forecast(np.where(ok, ade / np.maximum(n, 1), np.nan), np.where(ok, fde / np.maximum(n, 1), np.nan),
                    n.astype(np.int64))
