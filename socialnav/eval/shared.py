"""Metrics the field shares, and who caused each collision (docs/method.md §6 "Shared metrics", "Blame").

Per episode, vectorised over all the states of a list of traces of one scene (flat per-state
arrays with an episode index, as :mod:`socialnav.eval.metrics`; the neighbours of every state
in one gather, in blocks of bounded memory):

- ``collided_by_agent`` / ``collided_by_pedestrian``: at least one contact event that the agent /
  a pedestrian caused (:func:`blame`);
- ``spl``: success weighted by path length (Anderson et al. 2018);
- ``col_ii``: TrajNet++'s Col-II, a centre distance ≤ 0.2 m to a replayed neighbour at some state;
- ``min_ttc_s``: the smallest time to collision at constant velocities over the episode;
- ``jerk_mean``: the mean norm of the third derivative of the agent's position.

The timeout rate is :data:`socialnav.eval.metrics.METRIC_COLUMNS`' ``timeout`` already.
Neighbours are the replayed pedestrians on screen at each state's frame, without the replaced one
(``socialnav.env.replay.neighbours``; in a reactive crowd, where the crowd had them: the rollout measured
blame and TTC there and left them in the traces' ``extras``); their velocities are the scene's (backward differences,
docs/method.md §1), the agent's is ``speed · (cos h, sin h)`` of its state: both are the motion of
the frame that led into the state.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from socialnav.data.scene import Scene
from socialnav.env.replay import EnvParams, Reason, contact_starts
from socialnav.eval.trace import EpisodeTrace, flat_states

__all__ = ["BLAME_MIN_SPEED", "COL_II_DISTANCE", "SHARED_COLUMNS", "blame", "shared_metrics"]

SHARED_COLUMNS = ("collided_by_agent", "collided_by_pedestrian", "spl", "col_ii", "min_ttc_s", "jerk_mean")
BLAME_MIN_SPEED = 0.1     # m/s: an agent slower than this never causes a contact
COL_II_DISTANCE = 0.2     # m: TrajNet++'s collision distance (2 × its person radius of 0.1 m), centre to centre
_BLOCK_CELLS = 1 << 20    # (state, slot) cells per block of the TTC gather: < 100 MB of temporaries


def _neighbours(scene: Scene, frame: np.ndarray, col: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``ped_pos [M, K, 2]``, ``ped_vel [M, K, 2]`` (float32) and ``mask [M, K]`` of the states at ``frame [M]``
    whose replaced pedestrian is ``col [M]`` (as the environment reads them; after the scene: nobody)."""
    fr = np.minimum(frame, scene.n_frames)
    slots = scene.frame_slots_padded[fr]
    return scene.frame_pos[fr], scene.frame_vel[fr], (slots >= 0) & (slots != col[:, None])


def blame(agent_pos: np.ndarray, agent_vel: np.ndarray, ped_pos: np.ndarray, ped_vel: np.ndarray,
          ped_mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Who caused each contact event: ``(agent_caused [M] bool, partner [M] int64 slot)``.

    Args:
        agent_pos, agent_vel: ``[M, 2]`` the agent at the first state of each event (m, m/s).
        ped_pos, ped_vel: ``[M, K, 2]`` the pedestrians on screen then; ``ped_mask [M, K]`` the real ones.

    The partner is the nearest pedestrian (the one the event is about; distances as the environment's,
    float32). With u the unit vector from the agent to the partner, the agent closes at v_a · u and
    the partner at −v_p · u; the agent caused the contact when it moves at ≥ BLAME_MIN_SPEED and closes
    at least as fast as the partner (a tie is the agent's: it is the one expected to give way),
    otherwise the pedestrian did.
    """
    rel = ped_pos - agent_pos.astype(np.float32)[:, None, :]
    d2 = np.where(ped_mask, rel[..., 0] * rel[..., 0] + rel[..., 1] * rel[..., 1], np.float32(np.inf))
    partner = d2.argmin(axis=1)
    rows = np.arange(len(d2))
    r = rel[rows, partner].astype(np.float64)
    dist = np.hypot(r[:, 0], r[:, 1])
    u = r / np.where(dist > 0, dist, 1.0)[:, None]      # coincident centres: nobody closes, the moving agent's
    v_p = ped_vel[rows, partner].astype(np.float64)
    agent_closing = np.einsum("mc,mc->m", agent_vel, u)
    ped_closing = -np.einsum("mc,mc->m", v_p, u)
    moving = np.hypot(agent_vel[:, 0], agent_vel[:, 1]) >= BLAME_MIN_SPEED
    return moving & (agent_closing >= ped_closing), partner.astype(np.int64)


def time_to_collision(rel: np.ndarray, rel_vel: np.ndarray, radius: float) -> np.ndarray:
    """Time until two discs touch at constant velocities (s): 0 if they overlap now, inf if they never will.

    ``rel``, ``rel_vel``: ``[..., 2]`` the other's position and velocity minus one's own (m, m/s);
    ``radius``: the sum of the two radii (m). The smallest t ≥ 0 with ‖rel + t·rel_vel‖ = radius.
    """
    rx, ry, wx, wy = rel[..., 0], rel[..., 1], rel_vel[..., 0], rel_vel[..., 1]
    c = rx * rx + ry * ry - radius * radius
    b = rx * wx + ry * wy
    a = wx * wx + wy * wy
    disc = b * b - a * c
    closing = (b < 0) & (disc >= 0) & (a > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (-b - np.sqrt(np.maximum(disc, 0.0))) / np.where(a > 0, a, 1.0)
    return np.where(c < 0, 0.0, np.where(closing, np.maximum(t, 0.0), np.inf))


def shared_metrics(traces: list[EpisodeTrace], scene: Scene, env: EnvParams) -> pd.DataFrame:
    """One row per trace (same order, same index as :func:`socialnav.eval.metrics.episode_metrics`'s), one column
    per :data:`SHARED_COLUMNS`; every trace must be an episode of ``scene``."""
    if not traces:
        return pd.DataFrame(columns=list(SHARED_COLUMNS))
    if any(tr.scene != scene.name for tr in traces):
        raise ValueError(f"shared_metrics: every trace must be of scene {scene.name!r}, "
                         f"got {sorted({tr.scene for tr in traces})}")
    N = len(traces)
    ep, cont = flat_states(traces)
    pos = np.concatenate([tr.pos for tr in traces])
    heading = np.concatenate([tr.heading for tr in traces])
    speed = np.concatenate([tr.speed for tr in traces])
    vel = speed[:, None] * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    frame = np.concatenate([tr.frames for tr in traces])
    col = np.repeat(np.array([tr.col for tr in traces], np.int64), [tr.n_steps + 1 for tr in traces])
    contact = np.concatenate([tr.in_contact for tr in traces])
    min_d = np.concatenate([tr.min_ped_dist for tr in traces])

    # Blame: at the first state of every contact event (the rising edges the collision count counts).
    first = np.flatnonzero(contact_starts(contact, np.roll(contact, 1) & cont))
    reacted = [("ttc" in tr.extras) for tr in traces]
    if any(reacted) and not all(reacted):
        raise ValueError("shared_metrics: traces of a reactive crowd (extras 'ttc', 'agent_caused') and of the "
                         "replay cannot be mixed")
    if all(reacted):     # the pedestrians were where the crowd had them: the rollout measured them there
        by_agent = np.concatenate([tr.extras["agent_caused"] for tr in traces])[first]
    else:
        ppos, pvel, mask = _neighbours(scene, frame[first], col[first])
        by_agent, _ = blame(pos[first], vel[first], ppos, pvel, mask)
    agent_events = np.bincount(ep[first], weights=by_agent, minlength=N)
    ped_events = np.bincount(ep[first], weights=~by_agent, minlength=N)

    # Time to collision of every state with every neighbour on screen, in blocks of states.
    radius = env.agent_radius + env.ped_radius
    K = scene.frame_slots_padded.shape[1]
    ttc = np.full(pos.shape[0], np.inf)
    step = max(1, _BLOCK_CELLS // max(K, 1))
    flat_pos, flat_vel = scene.frame_pos.reshape(-1, 2), scene.frame_vel.reshape(-1, 2)
    if all(reacted):
        ttc = np.concatenate([tr.extras["ttc"] for tr in traces])
    for lo in range(0, 0 if all(reacted) else pos.shape[0], step):   # blocks bound the memory: one gather each
        sl = slice(lo, lo + step)
        fr = np.minimum(frame[sl], scene.n_frames)
        slots = scene.frame_slots_padded[fr]                                          # [M, K]
        pair = np.flatnonzero((slots >= 0) & (slots != col[sl, None]))               # (state, neighbour), by state
        if pair.size == 0:
            continue
        row = pair // K
        cell = fr[row] * K + (pair - row * K)                                         # its row of frame_pos
        t = time_to_collision(np.take(flat_pos, cell, axis=0) - np.take(pos[sl], row, axis=0),
                              np.take(flat_vel, cell, axis=0) - np.take(vel[sl], row, axis=0), radius)
        first_pair = np.flatnonzero(np.concatenate([[True], row[1:] != row[:-1]]))
        ttc[lo + row[first_pair]] = np.minimum.reduceat(t, first_pair)
    starts = np.concatenate([[0], np.cumsum([tr.n_steps + 1 for tr in traces])[:-1]])
    min_ttc = np.minimum.reduceat(ttc, starts)

    # Jerk: third differences of consecutive positions of one episode, / dt³.
    dt = env.dt
    jerk = np.zeros(pos.shape[0])
    ok = np.zeros(pos.shape[0], bool)
    if pos.shape[0] > 3:
        d3 = pos[3:] - 3 * pos[2:-1] + 3 * pos[1:-2] - pos[:-3]
        jerk[:-3] = np.hypot(d3[:, 0], d3[:, 1]) / dt ** 3
        ok[:-3] = cont[1:-2] & cont[2:-1] & cont[3:]
    n_jerk = np.bincount(ep, weights=ok.astype(np.float64), minlength=N)
    jerk_sum = np.bincount(ep, weights=np.where(ok, jerk, 0.0), minlength=N)

    # SPL: success · ℓ / max(path, ℓ), ℓ the start–goal distance (an episode that starts at its goal: ℓ / ℓ = 1).
    step_len = np.zeros(pos.shape[0])
    step_len[1:] = np.hypot(*(pos[1:] - pos[:-1]).T)
    path = np.bincount(ep, weights=np.where(cont, step_len, 0.0), minlength=N)
    start = np.stack([tr.pos[0] for tr in traces])
    direct = np.hypot(*(np.stack([tr.goal for tr in traces]) - start).T)
    longest = np.maximum(path, direct)
    collisions = np.bincount(ep[first], minlength=N)
    success = (np.array([tr.reason for tr in traces]) == Reason.GOAL) & (collisions == 0)   # the `success` column
    spl = success * np.where(longest > 0, direct / np.where(longest > 0, longest, 1.0), 1.0)

    return pd.DataFrame({
        "collided_by_agent": agent_events > 0,
        "collided_by_pedestrian": ped_events > 0,
        "spl": spl,
        "col_ii": np.bincount(ep, weights=min_d <= COL_II_DISTANCE, minlength=N) > 0,
        "min_ttc_s": np.where(np.isfinite(min_ttc), min_ttc, np.nan),
        "jerk_mean": np.where(n_jerk > 0, jerk_sum / np.maximum(n_jerk, 1), np.nan),
    })
