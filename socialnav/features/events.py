"""Event-triggered decisions (``env.decide_on``): when a held decision ends early because the risk changed.

A policy decides every ``env.control_every`` = k frames and holds its action in between. With
``env.decide_on`` other than ``interval`` it also decides at once, at a held frame, when the risk
features (docs/method.md §3, φ_R: 16 bins, each high / medium / low) differ from those at its last
decision:

- ``new_high``: a bin is high now that was not high at the decision;
- ``any_change``: any bin's level differs from the decision's.

The next decision then comes k frames after that one (or at the next event). The same rule runs in
three places, with the same numbers: the compiled decision step of training and of both SVFs
(``socialnav.env.kernels``, one episode at a time up to its first event, on the pedestrians that can
come within r2; :meth:`RiskEvents.__call__` gives every held frame's), and the frame-by-frame
evaluation of learned policies and of the scheduled baselines (:meth:`RiskEvents.levels` and
:meth:`RiskEvents.fires` through ``socialnav.control.base.DecisionSchedule``). The risk levels are
those of :func:`risk_block` whatever the policy's feature set (sam_gc policies re-decide on the same
events).
"""

from __future__ import annotations

import numpy as np

from socialnav.config import FeaturesConfig
from socialnav.data.scene import Scene
from socialnav.env import kernels
from socialnav.env.replay import EnvState, HeldMotion, Observation
from socialnav.features.core import RISK_LEVELS, FeatureSet, risk_constants, risk_levels

HIGH = RISK_LEVELS.index("high")
_MARGIN = 1e-3   # m: absorbs float32 rounding when pedestrians out of reach are skipped


class RiskEvents:
    """The event rule ``rule`` (``new_high`` | ``any_change``) with the risk constants of ``cfg``."""

    def __init__(self, rule: str, cfg: FeaturesConfig) -> None:
        if rule not in ("new_high", "any_change"):
            raise ValueError(f"decide_on {rule!r}: expected new_high or any_change (interval has no events)")
        self.rule, self.cfg = rule, cfg

    @property
    def compiled(self) -> tuple:
        """The rule and its constants as the compiled decision step takes them (``socialnav.env.kernels.advance``):
        ``(new_high, r2, r1, tau, speed_eps, speed_eps², sector width)``, the last five float32 as numpy casts them."""
        return (self.rule == "new_high", float(self.cfg.r2), *risk_constants(self.cfg))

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

        The risk levels at the decision (frame f) and at every held frame of every running episode, compiled
        (``socialnav.env.kernels.interval_events``), from only the pedestrians that can come within r2 of the
        agent in the interval. Bit-identical to :meth:`levels` on each frame's observation. The decision step
        itself runs the same rule inside its compiled loop (:attr:`compiled`), up to each episode's first event.
        """
        k, B = motion.k, s.batch
        m = k - 1
        fired = np.zeros((max(m, 0), B), bool)
        idx = np.flatnonzero(~s.done)
        if m <= 0 or idx.size == 0:
            return fired
        return kernels.interval_events(scene, idx, s.frame[idx], s.col[idx], s.pos[idx], s.heading[idx], s.speed[idx],
                                       motion.stride[idx], motion.pos, motion.heading, motion.speed, self.compiled,
                                       _MARGIN, B)
