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
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from socialnav.config import FEATURE_SETS, FeaturesConfig
from socialnav.env import kernels
from socialnav.env.replay import EnvParams, HeldEvents, Observation, wrap_angle
from socialnav.errors import InputError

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
@dataclass(frozen=True)
class FeatureSet:
    """A named, batched feature function bound to its constants. ``fs(obs) -> uint8 [B, dim]``."""

    name: str
    dim: int
    blocks: tuple[tuple[str, int], ...]
    fn: Callable[[Observation], np.ndarray]
    terminal: str = "last"    # features of a terminal state: "last" (kept) or "zero" (canonical)
    events: HeldEvents | None = None   # env.decide_on other than interval: socialnav.features.events.RiskEvents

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
        from socialnav.features.events import RiskEvents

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


def with_terminal_bits(phi: np.ndarray, obs: Observation, keep_features: bool = False) -> np.ndarray:
    """State vectors ``[B, dim + 2]``: features then the ``at_goal`` / ``collided`` bits.

    A terminal state is absorbing. With ``keep_features`` (``features.terminal_features: last``)
    it is the features of the state where the episode ended plus its bit; otherwise it is
    canonical: all features zero, one bit set, so the goal state and the collision state are
    each one state in the SVF. Why ``last`` is the default (docs/ablations.md): with zeroed
    terminal features every non-terminal state shares ~19 always-on input bits that no
    terminal state has, so those bits act as an "alive" indicator whose reward MEDIRL raises
    ~19x faster than the goal bit's whenever the agent collides more than the expert.
    """
    terminal = (obs.at_goal | obs.collided)[:, None]
    body = (phi if keep_features else np.where(terminal, 0, phi)).astype(np.uint8)
    return np.concatenate([body, obs.at_goal[:, None].astype(np.uint8), obs.collided[:, None].astype(np.uint8)],
                          axis=1)


def row_view(x: np.ndarray) -> np.ndarray:
    """``[N]`` one opaque item per row of a 2-D array (numpy's ``void`` of the row's bytes): rows compare and sort as
    byte strings, so one 1-D ``np.unique`` or ``searchsorted`` handles whole state vectors."""
    x = np.ascontiguousarray(x)
    return x.view(np.dtype((np.void, x.dtype.itemsize * x.shape[1]))).ravel()


def unique_rows(x: np.ndarray, weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Distinct rows of a 2-D uint8 array (sorted) and their summed weights (counts if None)."""
    if x.ndim != 2:
        raise ValueError(f"expected a 2-D array of state vectors, got shape {x.shape}")
    if x.shape[0] == 0:
        return x.copy(), np.zeros(0)
    _, first, inverse = np.unique(row_view(x), return_index=True, return_inverse=True)
    w = np.ones(x.shape[0]) if weights is None else np.asarray(weights, np.float64)
    sums = np.bincount(inverse.ravel(), weights=w, minlength=first.size)
    return x[first], sums


def unique_index(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct rows of a 2-D uint8 array (sorted, as :func:`unique_rows`) and the index of each row of ``x``
    among them (``[N]`` int64): ``x == unique[index]``."""
    u, _ = unique_rows(x)
    return u, np.searchsorted(row_view(u), row_view(x))


class RowTable:
    """The distinct rows of the uint8 state vectors added to it, ``[count, dim]`` in order of first occurrence, with
    each added row's index among them: what lets a network run once per distinct state and its outputs be kept
    for the states met again (a compiled hash table, :func:`socialnav.env.kernels.table_add`).

    A batch of a few hundred episodes holds about half as many distinct feature vectors, and an A2C rollout's 16
    decisions about a quarter (many states repeat: no one near, the goal ahead).
    """

    def __init__(self, dim: int, capacity: int = 1024) -> None:
        self.dim = int(dim)
        self.count = 0
        self._alloc(max(int(capacity), 1))

    def _alloc(self, capacity: int) -> None:
        self.rows = np.zeros((capacity, self.dim), np.uint8)
        size = 1
        while size < 2 * capacity:
            size *= 2
        self.table = np.full(size, -1, np.int64)

    @property
    def capacity(self) -> int:
        return int(self.rows.shape[0])

    @property
    def distinct(self) -> np.ndarray:
        """``[count, dim]`` the distinct rows so far (a view: copy it to keep it past :meth:`clear`)."""
        return self.rows[:self.count]

    def clear(self) -> None:
        self.count = 0
        self.table.fill(-1)

    def add(self, x: np.ndarray) -> np.ndarray:
        """Add the rows of ``x [N, dim]`` (uint8); return each one's index into :attr:`distinct` (``[N]`` int64).
        Rows not seen before are appended: ``distinct[old_count:]`` are the new ones."""
        if x.ndim != 2 or x.shape[1] != self.dim:
            raise ValueError(f"expected state vectors [N, {self.dim}], got shape {x.shape}")
        if self.count + x.shape[0] > self.capacity:     # grow, and re-add the rows kept: they keep their indices
            kept = self.rows[:self.count].copy()
            self._alloc(2 * (self.count + x.shape[0]))
            _, self.count = kernels.table_add(kept, self.rows, self.table, 0)
        index, self.count = kernels.table_add(x, self.rows, self.table, self.count)
        return index


def distinct_index(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct rows of a 2-D uint8 array, in order of first occurrence, and the index of each row of ``x`` among
    them (``[N]`` int64): ``x == distinct[index]`` (one :class:`RowTable`)."""
    if x.ndim != 2:
        raise ValueError(f"expected a 2-D array of state vectors, got shape {x.shape}")
    table = RowTable(x.shape[1], x.shape[0])
    index = table.add(x)
    return table.distinct.copy(), index
