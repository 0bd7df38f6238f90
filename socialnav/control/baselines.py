"""Hand-designed controllers (docs/method.md §5): potential field, social force, ORCA, straight to goal,
keep course and the ground-truth replay.

All of them are batched over the B episodes of a lock-step batch and deterministic.
Only ORCA loops in Python, over agents, because its library (pyrvo, RVO2) is per-agent.
"""

from __future__ import annotations

import numpy as np

from socialnav.config import OrcaConfig, PotentialFieldConfig, SocialForceConfig
from socialnav.control.base import Controller, DecisionSchedule, VelocityController, goal_direction, heading_speed
from socialnav.data.scene import Scene
from socialnav.env.replay import EnvParams, EnvState, Observation
from socialnav.features.core import FeatureSet
from socialnav.methods import scheduled_name

# RVO2 arguments that do not change ORCA's behaviour here, so they are constants, not params.
# Obstacle time horizon (s, RVO2's timeHorizonObst): the scenes have no static obstacles.
ORCA_OBSTACLE_HORIZON = 1.0
# Maximum speed of a replayed pedestrian (m/s): pedestrians get no neighbours and their data velocity,
# so the cap only has to exceed every walking speed.
ORCA_PEDESTRIAN_MAX_SPEED = 10.0
# Margin (m) added to twice the neighbour distance between the grid cells of two episodes (class Orca).
ORCA_CELL_MARGIN = 10.0


class Scheduled(Controller):
    """A velocity controller deciding on the learned policies' schedule (``<controller>_k<N>``).

    It decides every N frames since its last decision, and at once at the risk events of
    ``env.decide_on`` (:class:`~socialnav.control.base.DecisionSchedule`, the learned policies'
    own), and keeps course and speed in between: the comparison at equal decision rates
    (docs/method.md §2 "Control interval"). The inner controller still sees every frame (the social-force
    walker integrates its velocity every dt); only its action is held.
    """

    def __init__(self, inner: Controller, every: int, events=None, risk_features: FeatureSet | None = None) -> None:
        super().__init__(inner.env)
        self.inner = inner
        self.name = scheduled_name(inner.name, every)
        self.feature_set = risk_features if events is not None else None   # the rollout passes them every frame
        self.schedule = DecisionSchedule(every, events, self.feature_set)

    def reset(self, scene: Scene, state: EnvState) -> None:
        super().reset(scene, state)
        self.inner.reset(scene, state)
        self.schedule.reset(state)

    def take(self, idx: np.ndarray) -> None:
        self.inner.take(idx)
        self.schedule.take(idx)

    @property
    def hold_frames(self) -> int | None:
        return self.schedule.every if self.schedule.events is None and self.inner.stateless else None

    def act(self, obs: Observation, state: EnvState, features: np.ndarray | None = None) -> np.ndarray:
        actions = self.inner.act(obs, state)
        decide = self.schedule.decide(obs, state, features)
        return np.where(decide, actions, self.env.actions.keep).astype(np.int64)


class KeepCourse(Controller):
    """Always the action table's keep action (:attr:`ActionTable.keep`): keep the initial heading and speed."""

    name = "keep_course"

    def act(self, obs: Observation, state: EnvState, features: np.ndarray | None = None) -> np.ndarray:
        return np.full(obs.batch, self.env.actions.keep, np.int64)


class GroundTruth(Controller):
    """Replays the demonstration (the rollout calls ``step_ground_truth``); actions are -1."""

    name = "ground_truth"
    replays_ground_truth = True

    def act(self, obs: Observation, state: EnvState, features: np.ndarray | None = None) -> np.ndarray:
        return np.full(obs.batch, -1, np.int64)


class StraightToGoal(VelocityController):
    """The classic "linear" reference: at every step, head straight for the goal at the replaced
    pedestrian's mean speed, ignoring everyone.

    The speed is the pedestrian's own mean speed over its ground-truth track (path length /
    duration, :meth:`~socialnav.data.scene.Scene.mean_speeds`), capped at ``v_max``: the
    agent walks as fast as the person it replaces did on average, along the straight line.
    """

    name = "straight_to_goal"

    def reset(self, scene: Scene, state: EnvState) -> None:
        super().reset(scene, state)
        self._speed = np.minimum(scene.mean_speeds(state.col), self.env.v_max)

    def take(self, idx: np.ndarray) -> None:
        self._speed = self._speed[idx]

    def motion(self, obs: Observation, state: EnvState) -> tuple[np.ndarray, np.ndarray]:
        e_goal, _ = goal_direction(obs)
        heading, _ = heading_speed(e_goal, obs.heading)
        return heading, self._speed


class PotentialField(VelocityController):
    """Khatib's artificial potential field (paper Sec. V-D).

    Force F = k_att·û(g − p) + Σ_{d_i < d0} k_rep·(1/d_i − 1/d0)/d_i² · û(p − p_i), the
    attraction conic (unit length) so that a far goal does not drown the repulsion. Wanted
    heading: the direction of F; wanted speed: v_pref · min(1, d_min / slow_distance) ·
    min(1, d_goal / slow_distance), slowing near pedestrians and towards the goal. In an empty
    scene F points at the goal, so the agent drives straight to it.
    """

    name = "potential_field"

    def __init__(self, env: EnvParams, cfg: PotentialFieldConfig) -> None:
        super().__init__(env)
        self.cfg = cfg

    def force(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        """``(F [B, 2], d_min [B])``: the force and the distance to the nearest pedestrian (inf if none)."""
        cfg = self.cfg
        e_goal, _ = goal_direction(obs)
        d = np.sqrt(obs.ped_d2.astype(np.float64))                     # [B, K], inf where nobody
        near = d < cfg.influence
        dc = np.maximum(d, 1e-3)
        mag = np.where(near, cfg.k_rep * (1.0 / dc - 1.0 / cfg.influence) / (dc * dc), 0.0)
        away = -obs.ped_rel.astype(np.float64) / dc[..., None]          # û(p − p_i)
        rep = np.einsum("bk,bkc->bc", mag, np.where(near[..., None], away, 0.0))
        return cfg.k_att * e_goal + rep, d.min(axis=1, initial=np.inf)

    def motion(self, obs: Observation, state: EnvState) -> tuple[np.ndarray, np.ndarray]:
        f, d_min = self.force(obs)
        heading, _ = heading_speed(f, obs.heading)
        _, d_goal = goal_direction(obs)
        slow = self.cfg.slow_distance
        speed = self.cfg.preferred_speed * np.minimum(1.0, d_min / slow) * np.minimum(1.0, d_goal / slow)
        return heading, speed


class SocialForce(VelocityController):
    """Helbing–Molnár social force, vectorised over ``[B, K]``.

    dv/dt = (v_pref·ê_goal − v)/τ + Σ_i a·exp((r_sum − d_i)/b)·n_i·w(φ_i), n_i = û(p − p_i),
    w(φ) = λ + (1 − λ)(1 + cos φ)/2 with φ the angle between the walking direction and the
    pedestrian. The controller keeps the social-force walker's velocity v per episode,
    integrates it one dt per step and asks for it. (Integrating from the agent's quantised
    velocity instead would stall: one dt of the driving force turns by less than half of the
    10° action quantum, so the agent would never turn towards its goal.)
    """

    name = "social_force"
    stateless = False

    def __init__(self, env: EnvParams, cfg: SocialForceConfig) -> None:
        super().__init__(env)
        self.cfg = cfg

    def reset(self, scene: Scene, state: EnvState) -> None:
        super().reset(scene, state)
        self._v = state.velocity.copy()

    def take(self, idx: np.ndarray) -> None:
        self._v = self._v[idx]

    def force(self, obs: Observation, v: np.ndarray) -> np.ndarray:
        """Acceleration ``[B, 2]`` (m/s²) of walkers at ``obs.pos`` with velocity ``v``."""
        cfg = self.cfg
        e_goal, _ = goal_direction(obs)
        drive = (cfg.preferred_speed * e_goal - v) / cfg.tau
        r_sum = self.env.agent_radius + self.env.ped_radius
        d = np.sqrt(obs.ped_d2.astype(np.float64))                      # inf where nobody -> exp = 0
        dc = np.maximum(d, 1e-6)
        n = np.where(obs.ped_mask[..., None], -obs.ped_rel.astype(np.float64) / dc[..., None], 0.0)
        sp = np.hypot(v[:, 0], v[:, 1])
        e_v = np.where((sp > 1e-9)[:, None], v / np.maximum(sp, 1e-9)[:, None],
                       np.stack([np.cos(obs.heading), np.sin(obs.heading)], axis=1))
        cos_phi = -np.einsum("bkc,bc->bk", n, e_v)
        w = cfg.lambda_ + (1.0 - cfg.lambda_) * (1.0 + cos_phi) / 2.0
        mag = cfg.a * np.exp((r_sum - d) / cfg.b) * w
        return drive + np.einsum("bk,bkc->bc", mag, n)

    def motion(self, obs: Observation, state: EnvState) -> tuple[np.ndarray, np.ndarray]:
        v = self._v + self.env.dt * self.force(obs, self._v)
        sp = np.hypot(v[:, 0], v[:, 1])
        v = v * np.minimum(1.0, self.env.v_max / np.maximum(sp, 1e-9))[:, None]
        # The walker stays where the body is; a finished episode's walker freezes with it.
        self._v = np.where(obs.done[:, None], self._v, v)
        return heading_speed(self._v, obs.heading)


class Orca(VelocityController):
    """Optimal reciprocal collision avoidance through pyrvo (RVO2), one simulator for the whole batch.

    Each step, one RVO simulator holds every episode's agent and that episode's pedestrians
    within ``neighbor_dist``. Episodes must not see each other, so episode b is translated to
    its own cell of a grid (agent at the cell centre, its pedestrians at their relative
    positions); cells are farther apart than twice the neighbour distance, so no agent
    finds a neighbour of another episode. Pedestrians get no neighbours (they compute
    nothing) and their data velocity. After one ``do_step`` the agents' new velocities are
    the wanted motions. Cost: one ``add_agent`` per agent and per nearby pedestrian, plus one
    preferred-velocity set and one velocity read per agent, each step (~1 µs per call).

    Limitation: RVO2 assumes every neighbour takes half of the avoidance; replayed
    pedestrians do not react, so ORCA's margin against them is halved.
    """

    name = "orca"

    def __init__(self, env: EnvParams, cfg: OrcaConfig) -> None:
        super().__init__(env)
        self.cfg = cfg
        import pyrvo  # the C++ library: imported only when ORCA is used

        self._simulator = pyrvo.RVOSimulator
        self._cell = 2.0 * cfg.neighbor_dist + ORCA_CELL_MARGIN

    def motion(self, obs: Observation, state: EnvState) -> tuple[np.ndarray, np.ndarray]:
        cfg, env = self.cfg, self.env
        B = obs.batch
        side = int(np.ceil(np.sqrt(B)))
        origin = self._cell * np.stack([np.arange(B) % side, np.arange(B) // side], axis=1).astype(np.float64)
        e_goal, d_goal = goal_direction(obs)
        pref = e_goal * np.minimum(cfg.preferred_speed, d_goal / env.dt)[:, None]
        vel = state.velocity
        # RVO2 only looks at the max_neighbors nearest within neighbor_dist: add no others.
        d2 = obs.ped_d2
        if d2.shape[1] > cfg.max_neighbors:
            near = np.argpartition(d2, cfg.max_neighbors - 1, axis=1)[:, :cfg.max_neighbors]
            d2 = np.full_like(d2, np.inf)
            np.put_along_axis(d2, near, np.take_along_axis(obs.ped_d2, near, axis=1), axis=1)
        b, k = np.nonzero(d2 <= np.float32(cfg.neighbor_dist ** 2))
        ped_p = origin[b] + obs.ped_rel[b, k].astype(np.float64)
        ped_v = obs.ped_vel[b, k].astype(np.float64)
        # A fresh simulator every step: RVO2's k-d tree keeps pointers to cleared agents
        # (``clear_agents`` then ``do_step`` crashes), and building one costs microseconds.
        sim = self._simulator(env.dt, cfg.neighbor_dist, cfg.max_neighbors, cfg.time_horizon, ORCA_OBSTACLE_HORIZON,
                              env.agent_radius, env.v_max)
        add, set_pref = sim.add_agent, sim.set_agent_pref_velocity
        nd, mn, th, ra, vm = cfg.neighbor_dist, cfg.max_neighbors, cfg.time_horizon, env.agent_radius, env.v_max
        # Flat float lists (not lists of rows): far cheaper to build and to iterate.
        cols = (origin[:, 0], origin[:, 1], vel[:, 0], vel[:, 1], pref[:, 0], pref[:, 1])
        for i, (x, y, vx, vy, px, py) in enumerate(zip(*(c.tolist() for c in cols))):
            add((x, y), nd, mn, th, ORCA_OBSTACLE_HORIZON, ra, vm, (vx, vy))
            set_pref(i, (px, py))
        rp = env.ped_radius
        peds = (ped_p[:, 0], ped_p[:, 1], ped_v[:, 0], ped_v[:, 1])
        for x, y, vx, vy in zip(*(c.tolist() for c in peds)):
            add((x, y), 0.0, 0, th, ORCA_OBSTACLE_HORIZON, rp, ORCA_PEDESTRIAN_MAX_SPEED, (vx, vy))
        sim.do_step()
        get = sim.get_agent_velocity
        new = np.array([(u.x, u.y) for u in (get(i) for i in range(B))], np.float64).reshape(B, 2)
        return heading_speed(new, obs.heading)
