"""Event-triggered decisions (``env.decide_on``): when a held decision ends early because the risk changed.

A policy decides every ``env.control_every`` = k frames and holds its action in between. With
``env.decide_on`` other than ``interval`` it also decides at once, at a held frame, when the risk
features (docs/method.md §3, φ_R: 16 bins, each high / medium / low) differ from those at its last
decision:

- ``new_high``: a bin is high now that was not high at the decision;
- ``any_change``: any bin's level differs from the decision's.

The next decision then comes k frames after that one (or at the next event). The same rule runs in
three places, with the same numbers: the vectorised decision step of training and of both SVFs
(:meth:`RiskEvents.__call__`, all held frames of all episodes at once, on the pedestrians that can
come within r2), and the frame-by-frame evaluation of learned policies and of the scheduled
baselines (:meth:`RiskEvents.levels` and :meth:`RiskEvents.fires` through
``socialnav.control.base.DecisionSchedule``). The risk levels are those of :func:`risk_block`
whatever the policy's feature set (sam_gc policies re-decide on the same events).
"""

from __future__ import annotations

import numpy as np

from socialnav.config import FeaturesConfig
from socialnav.data.scene import Scene
from socialnav.env.replay import EnvState, HeldMotion, Observation
from socialnav.features.core import N_RISK_BINS, RISK_LEVELS, FeatureSet, Pairs, risk_bin_levels, risk_levels

HIGH = RISK_LEVELS.index("high")
_MARGIN = 1e-3   # m: absorbs float32 rounding when pedestrians out of reach are skipped


class RiskEvents:
    """The event rule ``rule`` (``new_high`` | ``any_change``) with the risk constants of ``cfg``."""

    def __init__(self, rule: str, cfg: FeaturesConfig) -> None:
        if rule not in ("new_high", "any_change"):
            raise ValueError(f"decide_on {rule!r}: expected new_high or any_change (interval has no events)")
        self.rule, self.cfg = rule, cfg

    def fires(self, now: np.ndarray, then: np.ndarray) -> np.ndarray:
        """``[...]`` bool: risk levels ``now [..., 16]`` call for a decision, given those at the last one ``then``."""
        if self.rule == "new_high":
            return ((now == HIGH) & (then != HIGH)).any(axis=-1)
        return (now != then).any(axis=-1)

    def levels(self, obs: Observation, features: np.ndarray | None = None,
               feature_set: FeatureSet | None = None) -> np.ndarray:
        """``[B, 16]`` risk level of each bin of ``obs`` (read from ``features`` when their set has the risk block)."""
        return risk_levels(obs, self.cfg, features, feature_set)

    def __call__(self, scene: Scene, s: EnvState, motion: HeldMotion) -> np.ndarray:
        """``[k − 1, B]`` bool: the held frames f + 1 … f + k − 1 at which each running episode decides again.

        The risk levels at the decision (frame f) and at every held frame, for every running episode,
        in one :func:`risk_block` call over a virtual batch of k × B observations that holds only the
        pedestrians that can be within r2 of the agent at some frame of the interval (a pedestrian d
        away at frame f, or at its first frame, is farther than r2 all along when
        d ≥ r2 + (k − 1)·(its largest one-frame step + the agent's)). Bit-identical to
        :meth:`levels` on each frame's observation.
        """
        k, B = motion.k, s.batch
        m = k - 1
        fired = np.zeros((max(m, 0), B), bool)
        idx = np.flatnonzero(~s.done)
        if m <= 0 or idx.size == 0:
            return fired
        T = scene.n_frames
        r2 = self.cfg.r2
        f0, col, p0, stride = s.frame[idx], s.col[idx], s.pos[idx], motion.stride[idx]
        reach = r2 + m * stride + _MARGIN                                                # [n]
        # Everyone on screen at f who can come within r2 ...
        fr = np.minimum(f0, T)
        slots = scene.frame_slots_padded[fr]
        d = scene.frame_pos[fr] - p0.astype(np.float32)[:, None, :]
        bound = reach[:, None].astype(np.float32) + np.float32(m) * scene.frame_step_max[fr]
        row, slot = np.nonzero((d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] < bound * bound)
                               & (slots != col[:, None]))
        rows, cols = [row], [slots[row, slot].astype(np.int64)]
        # ... and whoever enters during the interval.
        first_sorted = scene.first[scene.by_first]
        lo = np.searchsorted(first_sorted, f0 + 1, side="left")
        count = np.searchsorted(first_sorted, f0 + m, side="right") - lo
        if count.any():
            row = np.repeat(np.arange(idx.size), count)
            new = scene.by_first[np.repeat(lo, count) + np.arange(row.size) - np.repeat(np.cumsum(count) - count,
                                                                                          count)]
            e = scene.positions[scene.first[new], new].astype(np.float64) - p0[row]
            keep = (new != col[row]) & (np.hypot(e[:, 0], e[:, 1]) < reach[row] + m * scene.step_max[new])
            rows.append(row[keep])
            cols.append(new[keep])
        row, c = np.concatenate(rows), np.concatenate(cols)
        # The agent at frames f … f + k − 1 (the decision, then the held frames).
        pos = np.concatenate([s.pos[None], motion.pos[:m]])                             # [k, B, 2]
        heading = np.concatenate([s.heading[None], motion.heading[:m]])                 # [k, B]
        speed = np.concatenate([s.speed[None], motion.speed[:m]])
        ep = idx[row]
        at = f0[row][:, None] + np.arange(k)                                              # [M, k]
        present = (at >= scene.first[c][:, None]) & (at <= scene.last[c][:, None])       # a span per pedestrian
        cell = scene.span_cell(c[:, None], at)                                           # [column, frame]: adjacent
        rel = scene.span_positions[cell] - pos[:, ep].transpose(1, 0, 2).astype(np.float32)
        d2 = rel[..., 0] * rel[..., 0] + rel[..., 1] * rel[..., 1]
        pair, j = np.nonzero(present & (d2 <= np.float32(r2 * r2)))
        cell = cell[pair, j]
        pairs = Pairs.build(k * B, j * B + ep[pair], rel[pair, j], scene.span_velocities[cell],
                            d2[pair, j], heading.reshape(-1), speed.reshape(-1))
        levels = risk_bin_levels(pairs, self.cfg).reshape(k, B, N_RISK_BINS)
        return self.fires(levels[1:], levels[0][None])
