"""The controller interface shared by every evaluated method (docs/pipeline.md, "Interfaces kept stable").

A controller acts for all B episodes of a lock-step batch at once::

    ctrl.reset(scene, state)                 # a new batch of episodes starts
    actions = ctrl.act(obs, state)           # [B] int64 in [0, 35)
    ctrl.take(idx)                           # the batch was compacted to rows ``idx``
    if ctrl.has_reward:                      # learned (IRL) methods
        r = ctrl.reward(states)              # [N] learned reward of state vectors

Controllers that think in velocities (potential field, social force, ORCA, straight to
goal) turn their wanted heading and speed into one of the 35 actions through
:func:`socialnav.env.replay.action_for_motion`, so every method has the same body and the
same dynamics. ``ground_truth`` is the exception: the rollout replays the demonstration
with :func:`~socialnav.env.replay.step_ground_truth` and records its actions as -1.
"""

from __future__ import annotations

import numpy as np

from socialnav.data.scene import Scene
from socialnav.env.replay import EnvParams, EnvState, Observation, action_for_motion
from socialnav.features.core import FeatureSet


class Controller:
    """Base class: a batched, deterministic policy over the 35 actions.

    Attributes:
        name: the method name (``socialnav.config.METHODS``).
        replays_ground_truth: the rollout steps with ``step_ground_truth`` instead of ``act``.
        feature_set: the features the controller reads (learned policies), or None. The rollout
            computes them once per step and passes them as ``features`` (also used for the
            learned reward and the recorded risk levels).
        has_reward: :meth:`reward` gives a learned reward (IRL methods); False by default.
    """

    name: str = "controller"
    replays_ground_truth: bool = False
    feature_set: FeatureSet | None = None
    stateless: bool = True      # act() keeps nothing from one frame to the next (social force integrates a walker)

    @property
    def hold_frames(self) -> int | None:
        """Frames between this controller's decisions when nothing but the schedule makes it decide (and its
        action is held in between): then an evaluation may skip the frames in between; None: every frame."""
        return None

    def __init__(self, env: EnvParams) -> None:
        self.env = env

    def reset(self, scene: Scene, state: EnvState) -> None:
        """A new batch starts (``state`` from :func:`socialnav.env.replay.reset`)."""
        self.scene = scene

    def take(self, idx: np.ndarray) -> None:
        """The rollout kept only rows ``idx`` of the batch; per-episode memory follows them."""

    def act(self, obs: Observation, state: EnvState, features: np.ndarray | None = None) -> np.ndarray:
        """Actions ``[B]`` int64 in [0, 35) for every episode of the batch."""
        raise NotImplementedError

    @property
    def has_reward(self) -> bool:
        return False

    def reward(self, states: np.ndarray) -> np.ndarray:
        """Learned reward ``[N]`` float32 of state vectors ``[N, F + 2]`` (features + terminal bits);
        only where :attr:`has_reward`."""
        raise ValueError(f"{self.name}: no learned reward")


class DecisionSchedule:
    """When each episode of a batch decides: every ``every`` frames since its last decision, and at once on a
    risk event (``events``: ``socialnav.features.core.RiskEvents``, the rule of ``env.decide_on``).

    The frame-by-frame twin of :func:`socialnav.env.replay.step_decision`'s hold, for evaluation:
    ``decide(obs, state)`` is called at every frame of every running episode and says which decide
    now (every episode at its first frame). Learned policies and the ``<controller>_k<N>`` baselines
    use it, so both decide on the same schedule as training.
    """

    def __init__(self, every: int, events=None, feature_set: FeatureSet | None = None) -> None:
        self.every, self.events, self.feature_set = int(every), events, feature_set
        self._last: np.ndarray | None = None      # [B] frame (state.t) of each episode's last decision
        self._levels: np.ndarray | None = None    # [B, 16] risk levels at it

    def reset(self, state: EnvState) -> None:
        self._last = None
        self._levels = None

    def take(self, idx: np.ndarray) -> None:
        if self._last is not None:
            self._last = self._last[idx]
        if self._levels is not None:
            self._levels = self._levels[idx]

    def decide(self, obs: Observation, state: EnvState, features: np.ndarray | None = None) -> np.ndarray:
        """``[B]`` bool: which episodes decide at this frame (and remember it)."""
        first = self._last is None
        due = np.ones(state.batch, bool) if first else state.t - self._last >= self.every
        if self.events is not None:
            now = self.events.levels(obs, features, self.feature_set)
            if first:
                self._levels = now
            else:
                assert self._levels is not None   # set at every decision while there are events
                due |= self.events.fires(now, self._levels)
                self._levels = np.where(due[:, None], now, self._levels)
        self._last = np.where(due, state.t, 0 if self._last is None else self._last)   # None: first
        return due


class VelocityController(Controller):
    """A controller that wants a heading (rad) and a speed (m/s) per episode; the action follows."""

    def motion(self, obs: Observation, state: EnvState) -> tuple[np.ndarray, np.ndarray]:
        """Wanted ``(heading [B], speed [B])``."""
        raise NotImplementedError

    def act(self, obs: Observation, state: EnvState, features: np.ndarray | None = None) -> np.ndarray:
        heading, speed = self.motion(obs, state)
        return action_for_motion(state, heading, speed, self.env)


def goal_direction(obs: Observation) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors towards the goal ``[B, 2]`` and the distance to it ``[B]`` (m)."""
    g = obs.goal - obs.pos
    d = np.hypot(g[:, 0], g[:, 1])
    return g / np.maximum(d, 1e-9)[:, None], d


def heading_speed(v: np.ndarray, fallback_heading: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Heading and speed of velocities ``[B, 2]``; a (near) zero velocity keeps ``fallback_heading``."""
    speed = np.hypot(v[:, 0], v[:, 1])
    heading = np.where(speed > 1e-9, np.arctan2(v[:, 1], v[:, 0]), fallback_heading)
    return heading, speed
