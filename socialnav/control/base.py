"""The controller interface shared by every evaluated method (DESIGN.md "Interfaces worth keeping stable").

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
