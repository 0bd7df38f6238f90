"""A reactive crowd: replayed pedestrians that step around the agent and rejoin their recorded
paths (``socialnav.eval.rollout.rollout_scene(crowd=…)``).

In replay (:mod:`socialnav.env.replay`) every pedestrian is where the data puts it. Here each pedestrian of
each episode carries an offset Δ from its recorded position; what the agent would see is the recording plus
Δ. Per frame, on screen, a pedestrian within ``reaction_distance`` of the agent is pushed away from it
(social force, Helbing & Molnár 1995: A·exp((r − d)/B) along the line between them, plus a sideways part so
that a walker heading straight at the agent goes round it instead of stopping), and every offset relaxes back
to 0 with time constant ``rejoin_time`` (the pedestrian rejoins its recorded path):

    w = −Δ / τ + push,  |w| ≤ max_dodge_speed,   Δ ← Δ + w · dt.

A pedestrian far from the agent with Δ = 0 has w = 0 exactly, so a crowd that never meets the agent is the
replay to the bit. Pedestrians do not react to one another (their recorded motion already does). Everything
is batched over ``[B, K]`` slots (episodes × pedestrians on screen), no Python loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from socialnav.data.scene import Scene


@dataclass(frozen=True)
class CrowdParams:
    """How a replayed pedestrian reacts to the agent (SI units)."""

    reaction_distance: float = 2.0   # m, centre to centre: farther away it follows its recording (and rejoins)
    rejoin_time: float = 1.0         # s: time constant of the return to the recorded position
    repulsion: float = 1.0           # m/s: the push's speed at contact distance (A)
    repulsion_range: float = 0.3     # m: its e-folding length beyond contact (B)
    sidestep: float = 1.0            # the sideways part of the push, relative to its part away from the agent
    max_dodge_speed: float = 1.5     # m/s: the largest speed of the deviation from the recording


def push(rel: np.ndarray, ped_vel: np.ndarray, radius: float, p: CrowdParams) -> np.ndarray:
    """The push velocity of each pedestrian away from the agent, ``[..., 2]`` m/s.

    ``rel``: pedestrian minus agent position ``[..., 2]`` (m); ``ped_vel``: its recorded velocity (m/s);
    ``radius``: r_a + r_p. Zero beyond ``reaction_distance``. The sideways direction is the perpendicular
    to ``rel`` on the side the pedestrian is walking to (the anticlockwise one when it walks straight at
    the agent), so it keeps walking past.
    """
    dist = np.hypot(rel[..., 0], rel[..., 1])
    n = rel / np.where(dist > 0, dist, 1.0)[..., None]
    n = np.where((dist > 0)[..., None], n, np.array([1.0, 0.0]))       # coincident: push along +x
    side = np.stack([-n[..., 1], n[..., 0]], axis=-1)                   # n turned 90° anticlockwise
    ahead = np.einsum("...c,...c->...", side, ped_vel)
    side = np.where((ahead < 0)[..., None], -side, side)
    strength = np.where(dist < p.reaction_distance, p.repulsion * np.exp((radius - dist) / p.repulsion_range), 0.0)
    return strength[..., None] * (n + p.sidestep * side)


def react(offset: np.ndarray, ped_pos: np.ndarray, ped_vel: np.ndarray, mask: np.ndarray, agent_pos: np.ndarray,
          dt: float, radius: float, p: CrowdParams) -> np.ndarray:
    """One frame of the offsets of the pedestrians on screen: the new ``offset [B, K, 2]``.

    ``offset``: their offsets now; ``ped_pos``, ``ped_vel``: recorded positions and velocities ``[B, K, 2]``;
    ``mask [B, K]``: real pedestrians; ``agent_pos [B, 2]``. Padding slots keep offset 0.
    """
    rel = ped_pos + offset - agent_pos[:, None, :]
    w = -offset / p.rejoin_time + push(rel, ped_vel, radius, p)
    speed = np.hypot(w[..., 0], w[..., 1])
    w = w * np.minimum(1.0, p.max_dodge_speed / np.maximum(speed, 1e-12))[..., None]
    return np.where(mask[..., None], offset + w * dt, 0.0)


@dataclass
class ReactiveCrowd:
    """The offset of every pedestrian column of every episode from its recording, ``offset [B, P, 2]`` (m), and the
    velocity of that offset over the last frame, ``dodge [B, P, 2]`` (m/s; what the agent sees a pedestrian walk
    at is its recorded velocity plus it). float64."""

    offset: np.ndarray
    dodge: np.ndarray

    @classmethod
    def start(cls, scene: Scene, batch: int) -> ReactiveCrowd:
        return cls(np.zeros((batch, scene.n_peds, 2)), np.zeros((batch, scene.n_peds, 2)))

    def take(self, idx: np.ndarray) -> ReactiveCrowd:
        """The episodes ``idx`` (as ``socialnav.env.replay.take``)."""
        return ReactiveCrowd(self.offset[idx], self.dodge[idx])

    def on_screen(self, scene: Scene, frame: np.ndarray, col: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(ped_pos, ped_vel, mask, offset, dodge)`` of the pedestrians on screen at each episode's frame: recorded
        positions and velocities ``[B, K, 2]`` (float64), the mask ``[B, K]`` (without the replaced one), their
        offsets and the offsets' velocities ``[B, K, 2]``; the agent sees them at ``ped_pos + offset`` walking at
        ``ped_vel + dodge``."""
        fr = np.minimum(frame, scene.n_frames)
        slots = scene.frame_slots_padded[fr]
        mask = (slots >= 0) & (slots != col[:, None])
        rows = np.arange(len(fr))[:, None]
        safe = np.maximum(slots, 0)
        offset = np.where(mask[..., None], self.offset[rows, safe], 0.0)
        dodge = np.where(mask[..., None], self.dodge[rows, safe], 0.0)
        return scene.frame_pos[fr].astype(np.float64), scene.frame_vel[fr].astype(np.float64), mask, offset, dodge

    def step(self, scene: Scene, frame: np.ndarray, col: np.ndarray, agent_pos: np.ndarray, dt: float,
             radius: float, p: CrowdParams) -> None:
        """Advance the offsets of the pedestrians on screen at ``frame [B]`` by one frame (in place); the agent of
        episode b is at ``agent_pos[b]``. Pedestrians off screen keep their offsets (they are not seen)."""
        ped_pos, ped_vel, mask, offset, _ = self.on_screen(scene, frame, col)
        new = react(offset, ped_pos, ped_vel, mask, agent_pos, dt, radius, p)
        slots = scene.frame_slots_padded[np.minimum(frame, scene.n_frames)]
        b, k = np.nonzero(mask)
        self.dodge[b, slots[b, k]] = (new[b, k] - offset[b, k]) / dt
        self.offset[b, slots[b, k]] = new[b, k]
