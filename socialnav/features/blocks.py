"""The feature blocks every feature set is made of (their layouts: :mod:`socialnav.features.core`), each a
batched function of an :class:`~socialnav.env.replay.Observation` or of its agent-pedestrian pairs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from socialnav.config import FeaturesConfig
from socialnav.env import kernels
from socialnav.env.replay import EnvParams, Observation, wrap_angle

TWO_PI = 2.0 * np.pi
GOAL_ANGLE_EDGES = np.array([np.pi / 8, np.pi / 4, 3 * np.pi / 4])
ORIENTATION_EDGES = np.deg2rad([5.0, 15.0, 25.0, 45.0, 90.0])
SPEED_CLASS_EDGES = np.array([0.3, 0.6])          # m/s: <0.3, [0.3, 0.6), >= 0.6
HEADING_CLASS_EDGES = np.deg2rad([45.0, 135.0])   # rad: <45°, [45°, 135°), >= 135°
N_RISK_BINS = 16                                  # φ_R: inner ring sectors 0..7, then outer ring sectors 0..7
RISK_LEVELS = ("high", "medium", "low")           # the one-hot of each risk bin, in this order


def sector(theta: np.ndarray, n: int) -> np.ndarray:
    """Index of the sector of n containing angle ``theta`` (rad, relative to the heading), sector 0 centred ahead."""
    width = TWO_PI / n
    return (np.floor((theta + width / 2) / width).astype(np.int64)) % n


def one_hot(index: np.ndarray, n: int) -> np.ndarray:
    """``[..., n]`` uint8 one-hot of integer indices in [0, n)."""
    return (index[..., None] == np.arange(n)).astype(np.uint8)


@dataclass(frozen=True)
class Pairs:
    """(episode, pedestrian) pairs within ``radius`` of the agent, flattened, in the agent's frame.

    Every feature block only looks at pedestrians within r2 (1.35 m), typically a handful
    per agent out of the K on screen, so the geometry is computed on M ≪ B·K pairs.
    All arrays are ``[M]`` float32 except ``b`` (int64 episode index).
    """

    B: int
    b: np.ndarray
    lx: np.ndarray      # ahead component, m
    ly: np.ndarray      # left component, m
    dist: np.ndarray    # m
    theta: np.ndarray   # bearing relative to the heading, rad
    vx: np.ndarray      # pedestrian velocity, agent frame, m/s
    vy: np.ndarray
    speed: np.ndarray   # [B] agent speed, m/s

    @property
    def rvx(self) -> np.ndarray:
        """Pedestrian velocity minus agent velocity (the agent moves at (v, 0) in its own frame)."""
        return self.vx - self.speed[self.b]

    @classmethod
    def of(cls, obs: Observation, radius: float) -> Pairs:
        b, k = np.nonzero(obs.ped_d2 <= np.float32(radius * radius))
        return cls.build(obs.batch, b, obs.ped_rel[b, k], obs.ped_vel[b, k], obs.ped_d2[b, k], obs.heading, obs.speed)

    @classmethod
    def build(cls, B: int, b: np.ndarray, rel: np.ndarray, vel: np.ndarray, d2: np.ndarray, heading: np.ndarray,
              speed: np.ndarray) -> Pairs:
        """Pairs from the pedestrians' offsets ``rel`` and velocities ``vel`` ``[M, 2]`` and squared distances
        ``d2 [M]`` (float32, as in an Observation) of the episodes ``b [M]`` whose heading and speed are
        ``heading``, ``speed [B]`` (float64)."""
        c = np.cos(heading).astype(np.float32)[b]
        s = np.sin(heading).astype(np.float32)[b]
        dx, dy = rel[:, 0], rel[:, 1]
        wx, wy = vel[:, 0], vel[:, 1]
        lx = dx * c + dy * s
        ly = dy * c - dx * s
        return cls(B=B, b=b, lx=lx, ly=ly, dist=np.sqrt(d2), theta=np.arctan2(ly, lx), vx=wx * c + wy * s,
                   vy=wy * c - wx * s, speed=np.asarray(speed).astype(np.float32))


def binned_count(pairs: Pairs, bins: np.ndarray, select: np.ndarray, n_bins: int,
                 weights: np.ndarray | None = None) -> np.ndarray:
    """``[B, n_bins]`` float64: count (or sum of ``weights``) of selected pairs per (episode, bin); one bincount."""
    flat = (pairs.b * n_bins + bins)[select]
    w = None if weights is None else weights[select]
    return np.bincount(flat, weights=w, minlength=pairs.B * n_bins).reshape(pairs.B, n_bins)


# --------------------------------------------------------------------- blocks
def goal_block(obs: Observation) -> np.ndarray:
    """φ_GV (8) + φ_GA (4) + φ_O (6): ``[B, 18]`` uint8 (docs/method.md §3, Tables II–IV), in one compiled pass
    (``socialnav.env.kernels.goal_features``; :func:`numpy_goal_block` is its array form, which it reproduces)."""
    return kernels.goal_features(obs.pos, obs.goal, obs.heading, obs.prev_heading, GOAL_ANGLE_EDGES,
                                 ORIENTATION_EDGES, TWO_PI / 8)


def numpy_goal_block(obs: Observation) -> np.ndarray:
    """:func:`goal_block` as array operations: the goal's sector of 8 relative to the heading, the bin of its
    absolute angle (edges π/8, π/4, 3π/4) and the bin of the turn since the last decision (edges 5°, 15°, 25°,
    45°, 90°), each one-hot."""
    g = obs.goal - obs.pos
    psi = wrap_angle(np.arctan2(g[:, 1], g[:, 0]) - obs.heading)           # signed angle heading -> goal
    gv = sector(psi, 8)
    ga = np.searchsorted(GOAL_ANGLE_EDGES, np.abs(psi), side="right")
    turn = np.abs(wrap_angle(obs.heading - obs.prev_heading))
    oc = np.searchsorted(ORIENTATION_EDGES, turn, side="right")
    return np.concatenate([one_hot(gv, 8), one_hot(ga, 4), one_hot(oc, 6)], axis=1)


def risk_constants(cfg: FeaturesConfig) -> tuple:
    """``(r1, tau, speed_eps, speed_eps², sector width)``: the constants of the risk rule (:func:`risk_block`) as its
    float32 arithmetic meets them, cast as numpy casts a Python float that meets a float32 array."""
    f32 = np.float32
    return f32(cfg.r1), f32(cfg.tau), f32(cfg.speed_eps), f32(cfg.speed_eps ** 2), f32(TWO_PI / 8)


def observation_risk_levels(obs: Observation, cfg: FeaturesConfig) -> np.ndarray:
    """``[B, 16]`` int8 risk level of each bin of ``obs`` (0 high, 1 medium, 2 low), from every pedestrian within r2,
    in one compiled pass (``socialnav.env.kernels.risk_levels``; ``tests/env/test_kernels.py`` holds its numpy form).

    Each pedestrian falls in a bin (its sector of 8 relative to the heading, inner ring within r1, else outer).
    p_ap = p_a − p_p, o_ap = û(v_p) − û(v_a), α = ∠(p_ap, o_ap). With dot = p_ap·o_ap and
    cross = p_ap × o_ap: α < 90° ⟺ dot > 0, and tan(α)·‖p_ap‖ < τ ⟺ |cross|·‖p_ap‖ < τ·dot,
    so no trigonometry is needed: high ⟺ both. Low ⟺ dot < 0; medium otherwise (α = 90°, o_ap ≈ 0).
    A bin takes the highest risk among its pedestrians; an empty bin is low.
    """
    return kernels.risk_levels(obs.ped_rel, obs.ped_vel, obs.ped_d2, obs.heading, obs.speed, cfg.r2,
                               risk_constants(cfg))


def levels_one_hot(levels: np.ndarray) -> np.ndarray:
    """φ_R ``[B, 48]`` uint8 from the risk levels ``[B, 16]``: each bin one-hot [high, medium, low] (compiled)."""
    return kernels.levels_one_hot(levels)


def risk_block(obs: Observation, cfg: FeaturesConfig) -> np.ndarray:
    """φ_R: ``[B, 48]``, 16 bins × [high, medium, low] (Eq. 6, docs/method.md §3 worked cases) of
    :func:`observation_risk_levels`."""
    return levels_one_hot(observation_risk_levels(obs, cfg))


TTC_RADIUS = 4.0                                   # m: pedestrians the time-to-collision block looks at
TTC_EDGES = np.array([1.0, 2.0, 4.0])              # s: [0, 1), [1, 2), [2, 4), none within 4 s (or no course)


def time_to_contact(pairs: Pairs, contact: float) -> np.ndarray:
    """``[M]`` seconds until each pair's centres come within ``contact`` (m) at their current velocities: 0 when
    they already are, ``inf`` when they never do (moving apart, passing wide, or no relative motion).

    With p the pedestrian's position and w its velocity relative to the agent's, |p + w·t| = contact at
    t = (−p·w − √((p·w)² − |w|²(|p|² − contact²))) / |w|², the first root, when p·w < 0 and the root is real.
    """
    px, py, wx, wy = (a.astype(np.float64) for a in (pairs.lx, pairs.ly, pairs.rvx, pairs.vy))
    a = wx * wx + wy * wy
    b = px * wx + py * wy
    c = px * px + py * py - contact * contact
    disc = b * b - a * c
    closing = (b < 0) & (disc >= 0) & (a > 0)
    t = np.where(closing, (-b - np.sqrt(np.maximum(disc, 0.0))) / np.where(a > 0, a, 1.0), np.inf)
    return np.where(c <= 0, 0.0, t)


def ttc_block(pairs: Pairs, contact: float) -> np.ndarray:
    """Time to collision (beyond the paper, ``risk_ttc``): ``[B, 16]``, 4 sectors of 90° (ahead, left, behind,
    right) × a one-hot of the smallest time to contact among their pedestrians (:func:`time_to_contact`) in
    :data:`TTC_EDGES`' bins, the last one also for an empty sector."""
    smallest = np.full((pairs.B, 4), np.inf)
    np.minimum.at(smallest, (pairs.b, sector(pairs.theta, 4)), time_to_contact(pairs, contact))
    return one_hot(np.searchsorted(TTC_EDGES, smallest, side="right"), 4).reshape(pairs.B, 16)


def speed_block(obs: Observation, v_max: float) -> np.ndarray:
    """Own speed one-hot, 6 bins of v_max/6: ``[B, 6]``."""
    idx = np.minimum(np.floor(obs.speed / (v_max / 6) + 1e-9).astype(np.int64), 5)
    return one_hot(idx, 6)


def intimate_block(pairs: Pairs, radius: float) -> np.ndarray:
    """A pedestrian within ``radius`` in each of 8 sectors: ``[B, 8]``."""
    return (binned_count(pairs, sector(pairs.theta, 8), pairs.dist <= radius, 8) > 0).astype(np.uint8)


def sam_block(pairs: Pairs, cfg: FeaturesConfig) -> np.ndarray:
    """Social affinity map (Fahad et al.): ``[B, 71]`` (10 sectors × 7 + total count)."""
    B = pairs.B
    inner = pairs.dist <= cfg.r1
    bins = np.where(inner, sector(pairs.theta, 4), 4 + sector(pairs.theta, 6))
    sel = np.ones(pairs.b.shape, bool)
    count = binned_count(pairs, bins, sel, 10)
    sx = binned_count(pairs, bins, sel, 10, pairs.rvx.astype(np.float64))
    sy = binned_count(pairs, bins, sel, 10, pairs.vy.astype(np.float64))
    n = np.maximum(count, 1)
    mx, my = sx / n, sy / n                                   # mean relative velocity, agent frame
    heading_cls = np.searchsorted(HEADING_CLASS_EDGES, np.abs(np.arctan2(my, mx)), side="right")
    speed_cls = np.searchsorted(SPEED_CLASS_EDGES, np.hypot(mx, my), side="right")
    occupied = (count > 0)[..., None]
    per_sector = np.concatenate([
        np.minimum(count, cfg.count_cap)[..., None].astype(np.uint8),
        one_hot(heading_cls, 3) * occupied,
        one_hot(speed_cls, 3) * occupied,
    ], axis=2).reshape(B, 70)
    total = np.minimum(count.sum(axis=1), cfg.count_cap).astype(np.uint8)[:, None]
    return np.concatenate([per_sector, total], axis=1).astype(np.uint8)


def vasquez_f1_block(pairs: Pairs, cfg: FeaturesConfig) -> np.ndarray:
    """Vasquez et al. F1: density one-hot + per direction class a mean-relative-speed one-hot: ``[B, 12]``.

    Direction class by β = ∠(p_a − p_p, v_p − v_a): β < 45° coming towards, β > 135° or no
    relative motion going the same way, otherwise crossing.
    """
    B = pairs.B
    n = np.bincount(pairs.b, minlength=B)
    density = np.where(n < 2, 0, np.where(n <= 4, 1, 2))
    rvx, rvy = pairs.rvx, pairs.vy
    wn = np.sqrt(rvx * rvx + rvy * rvy)
    dot = -(pairs.lx * rvx + pairs.ly * rvy)                  # (p_a − p_p)·(v_p − v_a)
    cos_b = dot / np.maximum(pairs.dist * wn, 1e-12)
    cls = np.where(cos_b > np.cos(np.pi / 4), 0, np.where(cos_b < np.cos(3 * np.pi / 4), 2, 1))
    cls = np.where(wn > cfg.speed_eps, cls, 2)
    sel = np.ones(pairs.b.shape, bool)
    cnt = binned_count(pairs, cls, sel, 3)
    spd = binned_count(pairs, cls, sel, 3, wn.astype(np.float64)) / np.maximum(cnt, 1)
    speed_cls = np.searchsorted(SPEED_CLASS_EDGES, spd, side="right")
    blocks = one_hot(speed_cls, 3) * (cnt > 0)[..., None]
    return np.concatenate([one_hot(density, 3), blocks.reshape(B, 9)], axis=1).astype(np.uint8)


def f3_radius(params: EnvParams, cfg: FeaturesConfig) -> float:
    """Beyond this distance no pedestrian's F3 magnitude can exceed the threshold (anisotropy factor ≤ 1)."""
    r_sum = params.agent_radius + params.ped_radius
    if cfg.sf_threshold <= 0:
        return np.inf
    return r_sum + cfg.sf_b * max(np.log(cfg.sf_a / cfg.sf_threshold), 0.0)


def vasquez_f3_block(pairs: Pairs, params: EnvParams, cfg: FeaturesConfig) -> np.ndarray:
    """Vasquez et al. F3: counts of strong social-force neighbours in back / side / front: ``[B, 3]``.

    Magnitude A·exp((r_sum − d)/B)·(λ + (1 − λ)(1 + cos φ)/2), φ the bearing of the pedestrian.
    """
    r_sum = params.agent_radius + params.ped_radius
    cos_phi = np.where(pairs.dist > 0, pairs.lx / np.maximum(pairs.dist, 1e-12), 1.0)
    mag = cfg.sf_a * np.exp((r_sum - pairs.dist) / cfg.sf_b) * (cfg.sf_lambda + (1 - cfg.sf_lambda) * (1 + cos_phi) / 2)
    ab = np.abs(pairs.theta)
    region = np.where(ab >= 3 * np.pi / 4, 0, np.where(ab > np.pi / 4, 1, 2))   # back, side, front
    cnt = binned_count(pairs, region, mag > cfg.sf_threshold, 3)
    return np.minimum(cnt, cfg.count_cap).astype(np.uint8)


# ------------------------------------------------------------------- registry
