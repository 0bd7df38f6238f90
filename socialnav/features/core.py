"""Feature sets behind one registry (docs/method.md §3, paper Sec. IV-B).

A feature set is a batched, pure function of an :class:`~socialnav.env.replay.Observation`
returning a discrete ``uint8`` array ``[B, dim]`` (one-hot blocks and small capped counts),
so every state can be counted exactly for the SVF (docs/method.md §4).

All geometry is relative to the agent's heading, angles counter-clockwise positive;
"sector k of n" is the k-th of n equal sectors with sector 0 centred straight ahead
(sector 2 of 8 is the agent's left, sector 4 behind, sector 6 right).

Layouts (offsets in brackets):
- goal block (18): φ_GV goal-vector sector one-hot 8 [0:8], φ_GA goal-angle bin one-hot 4
  [8:12] (|angle| in [0, π/8), [π/8, π/4), [π/4, 3π/4), [3π/4, π]), φ_O orientation-change
  bin one-hot 6 [12:18] (edges 5°, 15°, 25°, 45°, 90°: between the agent's 10° turn quanta).
- ``risk`` (66): goal block [0:18], φ_R [18:66]: 16 bins (inner ring sectors 0..7, then outer
  ring sectors 0..7), each one-hot [high, medium, low].
- ``risk_ext`` (80): ``risk`` [0:66], own-speed one-hot 6 bins of v_max/6 [66:72], intimate
  flags per sector of 8 (a pedestrian within ``intimate``) [72:80].
- ``sam_gc`` (89): 10 SAM sectors (inner ring 4 × 90°, then outer ring 6 × 60°), each
  [count, rel-heading one-hot 3 (<45°, 45–135°, >135°), rel-speed one-hot 3 (<0.3, 0.3–0.6,
  ≥0.6 m/s)] [0:70], total count [70:71], goal block [71:89]. Counts capped at ``count_cap``.
- ``vasquez_f1_gc`` (30): density one-hot within r2 (<2, 2–4, ≥5) [0:3], then for the classes
  towards / crossing / same-way, a one-hot of their mean relative speed (<0.3, 0.3–0.6,
  ≥0.6 m/s) [3:12], goal block [12:30].
- ``vasquez_f3_gc`` (21): counts of pedestrians whose social-force magnitude exceeds the
  threshold, in the back / side / front sectors [0:3], goal block [3:21].

Event-triggered decisions (``env.decide_on``, :class:`RiskEvents`): when a held decision ends early because the
risk changed.
Event-triggered decisions (``env.decide_on``): when a held decision ends early because the risk changed.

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

The blocks are :mod:`socialnav.features.blocks`, the state rows :mod:`socialnav.features.rows`; both are
importable from here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from socialnav.config import FeaturesConfig
from socialnav.data.scene import Scene
from socialnav.env import kernels
from socialnav.env.replay import EnvParams, EnvState, HeldEvents, HeldMotion, Observation
from socialnav.errors import InputError
from socialnav.features.blocks import GOAL_ANGLE_EDGES as GOAL_ANGLE_EDGES
from socialnav.features.blocks import HEADING_CLASS_EDGES as HEADING_CLASS_EDGES
from socialnav.features.blocks import N_RISK_BINS as N_RISK_BINS
from socialnav.features.blocks import ORIENTATION_EDGES as ORIENTATION_EDGES
from socialnav.features.blocks import RISK_LEVELS as RISK_LEVELS
from socialnav.features.blocks import SPEED_CLASS_EDGES as SPEED_CLASS_EDGES
from socialnav.features.blocks import TTC_EDGES as TTC_EDGES
from socialnav.features.blocks import TTC_RADIUS as TTC_RADIUS
from socialnav.features.blocks import TWO_PI as TWO_PI
from socialnav.features.blocks import Pairs as Pairs
from socialnav.features.blocks import binned_count as binned_count
from socialnav.features.blocks import f3_radius as f3_radius
from socialnav.features.blocks import goal_block as goal_block
from socialnav.features.blocks import intimate_block as intimate_block
from socialnav.features.blocks import levels_one_hot as levels_one_hot
from socialnav.features.blocks import numpy_goal_block as numpy_goal_block
from socialnav.features.blocks import observation_risk_levels as observation_risk_levels
from socialnav.features.blocks import one_hot as one_hot
from socialnav.features.blocks import risk_block as risk_block
from socialnav.features.blocks import risk_constants as risk_constants
from socialnav.features.blocks import sam_block as sam_block
from socialnav.features.blocks import sector as sector
from socialnav.features.blocks import speed_block as speed_block
from socialnav.features.blocks import time_to_contact as time_to_contact
from socialnav.features.blocks import ttc_block as ttc_block
from socialnav.features.blocks import vasquez_f1_block as vasquez_f1_block
from socialnav.features.blocks import vasquez_f3_block as vasquez_f3_block
from socialnav.features.rows import RowTable as RowTable
from socialnav.features.rows import distinct_index as distinct_index
from socialnav.features.rows import row_view as row_view
from socialnav.features.rows import unique_index as unique_index
from socialnav.features.rows import unique_rows as unique_rows
from socialnav.features.rows import with_terminal_bits as with_terminal_bits
from socialnav.methods import FEATURE_SETS


@dataclass(frozen=True)
class FeatureSet:
    """A named, batched feature function bound to its constants. ``fs(obs) -> uint8 [B, dim]``."""

    name: str
    dim: int
    blocks: tuple[tuple[str, int], ...]
    fn: Callable[[Observation], np.ndarray]
    terminal: str = "last"    # features of a terminal state: "last" (kept) or "zero" (canonical)
    events: HeldEvents | None = None   # env.decide_on other than interval: RiskEvents

    def __call__(self, obs: Observation) -> np.ndarray:
        out = self.fn(obs)
        if out.shape != (obs.batch, self.dim):  # pragma: no cover - guards the layouts above
            raise AssertionError(f"{self.name}: produced {out.shape}, expected {(obs.batch, self.dim)}")
        return out

    def states(self, phi: np.ndarray, obs: Observation) -> np.ndarray:
        """State vectors ``[B, dim + 2]`` of features ``phi`` of ``obs`` (:func:`with_terminal_bits`)."""
        return with_terminal_bits(phi, obs, keep_features=self.terminal == "last")

    def block_slice(self, name: str) -> slice | None:
        """Columns of block ``name`` in this set's features (e.g. ``"risk"`` → ``slice(18, 66)``), None if absent."""
        start = 0
        for block, width in self.blocks:
            if block == name:
                return slice(start, start + width)
            start += width
        return None


GOAL_BLOCKS = (("goal_vector", 8), ("goal_angle", 4), ("orientation_change", 6))


def make_feature_set(name: str, cfg: FeaturesConfig, params: EnvParams) -> FeatureSet:
    """The feature set registered under ``name``; InputError naming the known ones otherwise."""
    if name not in FEATURE_SETS:
        raise InputError(f"unknown feature set {name!r}; expected one of {list(FEATURE_SETS)}")

    r2 = cfg.r2
    r_ext = max(cfg.r2, cfg.intimate)
    r_f3 = f3_radius(params, cfg)

    def risk(obs: Observation) -> np.ndarray:
        return np.concatenate([goal_block(obs), risk_block(obs, cfg)], axis=1)

    def risk_ext(obs: Observation) -> np.ndarray:
        pairs = Pairs.of(obs, r_ext)
        return np.concatenate([goal_block(obs), risk_block(obs, cfg), speed_block(obs, params.v_max),
                               intimate_block(pairs, cfg.intimate)], axis=1)

    contact = params.agent_radius + params.ped_radius
    r_ttc = max(cfg.r2, TTC_RADIUS)

    def risk_ttc(obs: Observation) -> np.ndarray:
        return np.concatenate([goal_block(obs), risk_block(obs, cfg), ttc_block(Pairs.of(obs, r_ttc), contact)], axis=1)

    def sam_gc(obs: Observation) -> np.ndarray:
        return np.concatenate([sam_block(Pairs.of(obs, r2), cfg), goal_block(obs)], axis=1)

    def vasquez_f1_gc(obs: Observation) -> np.ndarray:
        return np.concatenate([vasquez_f1_block(Pairs.of(obs, r2), cfg), goal_block(obs)], axis=1)

    def vasquez_f3_gc(obs: Observation) -> np.ndarray:
        return np.concatenate([vasquez_f3_block(Pairs.of(obs, r_f3), params, cfg), goal_block(obs)], axis=1)

    table = {
        "risk": (risk, GOAL_BLOCKS + (("risk", 48),)),
        "risk_ext": (risk_ext, GOAL_BLOCKS + (("risk", 48), ("own_speed", 6), ("intimate", 8))),
        "risk_ttc": (risk_ttc, GOAL_BLOCKS + (("risk", 48), ("ttc", 16))),
        "sam_gc": (sam_gc, (("sam_sectors", 70), ("sam_total", 1)) + GOAL_BLOCKS),
        "vasquez_f1_gc": (vasquez_f1_gc, (("density", 3), ("direction_speed", 9)) + GOAL_BLOCKS),
        "vasquez_f3_gc": (vasquez_f3_gc, (("force_counts", 3),) + GOAL_BLOCKS),
    }
    fn, blocks = table[name]
    events = None
    if params.decide_on != "interval":
        events = RiskEvents(params.decide_on, cfg)
    return FeatureSet(name=name, dim=sum(n for _, n in blocks), blocks=blocks, fn=fn, terminal=cfg.terminal_features,
                      events=events)


def risk_levels(obs: Observation, cfg: FeaturesConfig, features: np.ndarray | None = None,
                feature_set: FeatureSet | None = None) -> np.ndarray:
    """``[B, 16]`` int8 risk level per bin (index into :data:`RISK_LEVELS`: 0 high, 1 medium, 2 low).

    Reads the risk block of ``features`` (the features of ``obs``) when ``feature_set`` has one,
    otherwise computes :func:`risk_block` of ``obs``.
    """
    sl = None if features is None or feature_set is None else feature_set.block_slice("risk")
    if sl is None:
        return observation_risk_levels(obs, cfg)
    assert features is not None   # sl is None without features
    return features[:, sl].reshape(-1, N_RISK_BINS, len(RISK_LEVELS)).argmax(axis=2).astype(np.int8)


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
