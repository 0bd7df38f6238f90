"""Per-episode evaluation metrics (docs/method.md §6), vectorised over the episodes of a list of traces.

The traces are concatenated into flat per-state arrays with an episode index, so every metric
is one ``bincount`` / ``reduceat`` over all episodes, not a loop.

Column ``outcome``: :data:`socialnav.eval.outcome.OUTCOMES` (success, goal_after_collision,
collision, timeout), from :func:`socialnav.eval.outcome.outcome`.

Distances to pedestrians are centre-to-centre (m); "in contact" is centre distance < r_a + r_p.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from socialnav.env.replay import Reason, contact_starts, wrap_angle
from socialnav.eval.outcome import OUTCOMES, outcome
from socialnav.eval.rollout import Drift
from socialnav.eval.trace import EpisodeTrace, flat_states

# OUTCOMES is re-exported: the values of the ``outcome`` column.
__all__ = ["FAILURE_COLUMNS", "ID_COLUMNS", "METRIC_COLUMNS", "OUTCOMES", "add_drift", "drift_columns",
           "episode_metrics", "failure_metrics"]

ID_COLUMNS = ("method", "seed", "dataset", "scene", "ped_id", "outcome", "steps", "horizon")
METRIC_COLUMNS = (
    "success", "goal_reached", "collided", "collisions", "timeout", "orientation_change_deg",
    "orientation_total_deg", "path_length", "path_length_ratio", "time_to_goal_s", "min_ped_distance",
    "intimate_fraction", "personal_fraction", "reward_high_risk", "reward_low_risk",
)


def drift_columns(segments: list[int]) -> list[str]:
    return [f"drift_{s}" for s in segments] + [f"drift_acc_{s}" for s in segments]


def episode_metrics(traces: list[EpisodeTrace], dt: float, intimate: float, personal: float) -> pd.DataFrame:
    """One row per trace: the id columns and every column of :data:`METRIC_COLUMNS`.

    Args:
        traces: evaluated episodes.
        dt: seconds per step (1 / fps).
        intimate, personal: radii of the intimate / personal space (m; ``eval.intimate``, ``eval.personal``).
    """
    if not traces:
        return pd.DataFrame(columns=list(ID_COLUMNS + METRIC_COLUMNS))
    N = len(traces)
    ep, cont = flat_states(traces)
    steps = np.array([tr.n_steps for tr in traces], np.int64)
    length = steps + 1
    heading = np.concatenate([tr.heading for tr in traces])
    pos = np.concatenate([tr.pos for tr in traces])
    contact = np.concatenate([tr.in_contact for tr in traces])
    min_d = np.concatenate([tr.min_ped_dist for tr in traces])
    reason = np.array([tr.reason for tr in traces])
    goal = np.stack([tr.goal for tr in traces])
    start = np.stack([tr.pos[0] for tr in traces])
    # The learned reward of the states with a high-risk bin and of those without (NaN: no learned reward).
    reward = np.concatenate([tr.reward.astype(np.float64) if tr.reward is not None else np.full(tr.n_steps + 1, np.nan)
                             for tr in traces])
    high = np.concatenate([(tr.risk_levels == 0).any(axis=1) if tr.risk_levels is not None
                           else np.zeros(tr.n_steps + 1, bool) for tr in traces])

    def per_episode(values: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        w = values if mask is None else np.where(mask, values, 0)
        return np.bincount(ep, weights=w.astype(np.float64), minlength=N)

    # Orientation change: Σ_t |wrap(h_t − h_{t−1})| over the episode, then per step, degrees.
    dh = np.zeros_like(heading)
    dh[1:] = np.abs(wrap_angle(heading[1:] - heading[:-1]))
    turn_total = np.rad2deg(per_episode(dh, cont))
    # Distinct contact events: rising edges within each episode, a contact at the reset state counting as one.
    events = contact_starts(contact, np.roll(contact, 1) & cont)
    collisions = per_episode(events).round().astype(np.int64)
    step_len = np.zeros(len(pos))
    step_len[1:] = np.hypot(*(pos[1:] - pos[:-1]).T)
    path = per_episode(step_len, cont)
    direct = np.hypot(*(goal - start).T)
    starts = np.concatenate([[0], np.cumsum(length)[:-1]])
    goal_reached = reason == Reason.GOAL
    collided = collisions > 0
    return pd.DataFrame({
        "method": [tr.method for tr in traces],
        "seed": np.array([tr.seed for tr in traces], np.int64),
        "dataset": [tr.dataset for tr in traces],
        "scene": [tr.scene for tr in traces],
        "ped_id": np.array([tr.ped_id for tr in traces], np.int64),
        "outcome": outcome(goal_reached, collided),
        "steps": steps,
        "horizon": np.array([tr.horizon for tr in traces], np.int64),
        "success": goal_reached & ~collided,
        "goal_reached": goal_reached,
        "collided": collided,
        "collisions": collisions,
        "timeout": reason == Reason.TIMEOUT,
        "orientation_change_deg": np.where(steps > 0, turn_total / np.maximum(steps, 1), 0.0),
        "orientation_total_deg": turn_total,
        "path_length": path,
        "path_length_ratio": np.where(direct > 1e-9, path / np.maximum(direct, 1e-9), np.nan),
        "time_to_goal_s": np.where(goal_reached, steps * dt, np.nan),
        "min_ped_distance": np.minimum.reduceat(min_d, starts),
        "intimate_fraction": per_episode(min_d < intimate) / length,
        "personal_fraction": per_episode(min_d < personal) / length,
        "reward_high_risk": _masked_mean(per_episode, reward, high),
        "reward_low_risk": _masked_mean(per_episode, reward, ~high),
    })


# Where an episode fails (appended after every other column, so metrics.json's earlier draws stay as they were):
# the pedestrians within r2 at its decisive state (the first contact of a collided episode, else its last state)
# and the distance left to its goal at its end (what a timeout had still to walk).
FAILURE_COLUMNS = ("end_density", "end_goal_distance")


def failure_metrics(traces: list[EpisodeTrace]) -> pd.DataFrame:
    """One row per trace (the order of :func:`episode_metrics`), the columns of :data:`FAILURE_COLUMNS`.
    ``end_density`` is NaN for a trace without ``extras["near"]`` (``socialnav.eval.rollout.rollout_scene``)."""
    if not traces:
        return pd.DataFrame(columns=list(FAILURE_COLUMNS))
    lengths = np.array([tr.n_steps + 1 for tr in traces], np.int64)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    contact = np.concatenate([tr.in_contact for tr in traces])
    ep = np.repeat(np.arange(len(traces)), lengths)
    # First contact state per episode (argmax of a boolean row); the last state where there is none.
    offset = np.arange(contact.size) - starts[ep]
    first = np.full(len(traces), np.iinfo(np.int64).max)
    np.minimum.at(first, ep[contact], offset[contact])
    decisive = np.where(first < lengths, first, lengths - 1)
    has_near = all("near" in tr.extras for tr in traces)
    density = (np.concatenate([tr.extras["near"] for tr in traces])[starts + decisive].astype(np.float64)
               if has_near else np.full(len(traces), np.nan))
    end = np.stack([tr.pos[-1] for tr in traces])
    goal = np.stack([tr.goal for tr in traces])
    return pd.DataFrame({"end_density": density, "end_goal_distance": np.hypot(*(goal - end).T)})


def _masked_mean(per_episode, values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Per episode, the mean of ``values`` over its states where ``mask`` (NaN where none, or no values)."""
    ok = mask & np.isfinite(values)
    n = per_episode(ok.astype(np.float64))
    return np.where(n > 0, per_episode(np.where(ok, values, 0.0)) / np.maximum(n, 1), np.nan)


def add_drift(episodes: pd.DataFrame, drifts: list[Drift]) -> pd.DataFrame:
    """Append ``drift_<S>`` and ``drift_acc_<S>`` columns (episodes in the same order as the drifts' rows)."""
    out = episodes.copy()
    for d in drifts:
        out[f"drift_{d.segment}"] = d.mean
    for d in drifts:
        out[f"drift_acc_{d.segment}"] = d.accumulated
    return out
