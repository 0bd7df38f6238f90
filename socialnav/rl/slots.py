"""Lock-step training slots: the environment side of :class:`socialnav.rl.a2c.A2C`, without a learner.

B slots of one scene advance one decision (``env.control_every`` frames,
:func:`~socialnav.env.replay.step_decision`) per :meth:`EpisodeSlots.step`. Slot episodes replay the
training pedestrians from a deterministic queue that cycles over ``order`` (by default the training
columns in order, exactly as A2C's): slot i starts with ``order[i % n]``, and an episode that ends is
restarted (:meth:`EpisodeSlots.restart_slots`) with the next queue items, in slot order.

Rewards are A2C's: ``reward_fn`` of the reached state vectors (features + terminal bits) times
:func:`~socialnav.rl.a2c.transition_weight` (the absorbing tail of a terminal state in closed form,
0 for the state reached at the horizon), so a solver that maximises the discounted return of these
rewards with the same gamma solves the MDP that A2C solves. ``reward_fn=None`` pays 0.

Terminated vs truncated as Gymnasium defines them: an episode that reaches its goal or collides
(``Reason.GOAL`` / ``Reason.COLLISION``) is *terminated*; one that reaches its horizon H_p
(``Reason.TIMEOUT``) is *truncated* (the state carries no time). A2C bootstraps 0 after both: the
horizon is part of the task; a solver that wants the same should not bootstrap truncations either.

Nothing here knows Gymnasium or SB3: :mod:`socialnav.gym` and :mod:`socialnav.rl.sb3_ppo` wrap it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np
import torch

from socialnav.data.scene import Scene
from socialnav.env.replay import (
    EnvParams,
    EnvState,
    Observation,
    Reason,
    check_actions,
    decision_horizons,
    decisions_taken,
    reset,
    step_decision,
    take,
)
from socialnav.features.core import FeatureSet


@dataclass(frozen=True)
class Transition:
    """One lock-step transition of all B episodes: what a reward function may look at besides the state vectors.

    ``actions`` and ``prev_features`` (set by :meth:`EpisodeSlots.step`) are what a reward of
    (s, a, s') needs beyond the reached state, e.g. AIRL's log D − log(1 − D) = f(s, s') − log π(a|s)
    (``socialnav.il.adversarial``).
    """

    prev: EnvState    # before the step
    state: EnvState   # after the step (the reached state)
    obs: Observation  # observation of ``state``
    actions: np.ndarray | None = None        # int64 [B]: the actions taken
    prev_features: np.ndarray | None = None  # uint8 [B, F]: the features of ``prev`` (the policy's input)


RewardFn = Callable[[np.ndarray, Transition], np.ndarray]
"""``reward_fn(state_vectors uint8 [B, F + 2], transition) -> float32 [B]``: reward of the reached states."""


def transition_weight(state: EnvState, gamma: float, control_every: int = 1) -> np.ndarray:
    """``[B]`` multiplier of each reached state's reward: the absorbing tail in closed form.

    In decisions (k = ``control_every`` frames each): m = D_p − d counted decisions remain
    from the reached decision d = ceil(t / k), D_p = ceil(H_p / k) (the SVF weight of a
    terminal state). Terminal: Σ_{j<m} γ^j = (1 − γ^m)/(1 − γ) (m when γ = 1). Otherwise 1
    while d < D_p and 0 for the state reached at d = D_p (not counted by the SVF).
    """
    m = np.maximum(decision_horizons(state.horizon, control_every) - decisions_taken(state.t, control_every),
                   0).astype(np.float64)
    terminal = state.at_goal | state.collided
    tail = m if gamma == 1.0 else (1.0 - gamma ** m) / (1.0 - gamma)
    return np.where(terminal, tail, (m > 0).astype(np.float64))


def restart_slots(scene: Scene, state: EnvState, slots: np.ndarray, cols: np.ndarray,
                  params: EnvParams) -> tuple[EnvState, Observation]:
    """Reset episodes ``slots`` of ``state`` to fresh episodes of pedestrian columns ``cols`` (same length).

    Returns the spliced ``[B]`` state and the observation of the fresh episodes only
    (``[len(slots)]``, rows in the order of ``slots``). One reset of the restarted slots; the
    splice is one fancy-index assignment per state field.
    """
    fresh, fresh_obs = reset(scene, cols, params)
    merged = {}
    for f in fields(EnvState):
        arr = getattr(state, f.name).copy()
        arr[slots] = getattr(fresh, f.name)
        merged[f.name] = arr
    return EnvState(**merged), fresh_obs




@dataclass(frozen=True)
class SlotStep:
    """One decision of all B slots (before any restart): every field ``[B]`` except ``features [B, F]``.

    Slots whose episode had already ended before the step (absorbed, waiting for a restart) report
    reward 0 and neither flag.
    """

    features: np.ndarray    # uint8 [B, F]: features of the reached states
    reward: np.ndarray      # float32: reward of the transition (absorbing tail included)
    terminated: np.ndarray  # bool: the episode ended in this step at its goal or in a collision
    truncated: np.ndarray   # bool: the episode reached its horizon H_p in this step
    reason: np.ndarray      # int8 Reason of the reached state (RUNNING while the episode runs)
    col: np.ndarray         # int64 pedestrian column of the episode that took the step

    @property
    def ended(self) -> np.ndarray:
        return self.terminated | self.truncated


class EpisodeSlots:
    """B lock-step episodes of ``scene`` restarted from a cyclic pedestrian queue (see module docstring).

    Args:
        scene, cols: the scene and its training pedestrian columns ``[n]``.
        params: environment constants (``terminate_on_collision`` decides whether a collision ends
            an episode).
        features: the feature set of the observations; the reward sees its state vectors.
        reward_fn: reward of reached states (:data:`~socialnav.rl.a2c.RewardFn`), read at every step
            (a reward net updated in place applies at once); None pays 0.
        gamma: discount per decision of the absorbing tail (``rl.discount(dt · k)``; 0: the plain reward).
        batch: B (default: one slot per column).
        order: the queue's cycle of columns (default: ``cols`` in order; ``train.pool_sample`` draws it).
    """

    def __init__(self, scene: Scene, cols: np.ndarray, params: EnvParams, features: FeatureSet,
                 reward_fn: RewardFn | None, gamma: float, *, batch: int | None = None,
                 order: np.ndarray | None = None) -> None:
        self.scene, self.params, self.features, self.reward_fn = scene, params, features, reward_fn
        self.cols = np.asarray(cols, np.int64)
        self.gamma = float(gamma)
        self.batch = self.cols.size if batch is None else int(batch)
        if self.cols.size == 0 or self.batch < 1:
            raise ValueError("EpisodeSlots needs at least one training column and one slot")
        self.order = self.cols.copy() if order is None else np.asarray(order, np.int64).copy()
        if self.order.ndim != 1 or self.order.size == 0:
            raise ValueError(f"queue order must be a non-empty 1-D array of columns, got shape {self.order.shape}")
        self.queue = 0
        self.state: EnvState | None = None
        self.phi = np.zeros((self.batch, features.dim), np.uint8)

    def _next_cols(self, k: int) -> np.ndarray:
        cols = self.order[(self.queue + np.arange(k)) % self.order.size]
        self.queue += k
        return cols

    def restart(self, order: np.ndarray | None = None) -> np.ndarray:
        """Start every slot afresh from the head of the queue (optionally a new cycle ``order`` of the
        columns); returns the features ``[B, F]`` (a copy)."""
        if order is not None:
            order = np.asarray(order, np.int64)
            if order.ndim != 1 or order.size == 0:
                raise ValueError(f"queue order must be a non-empty 1-D array of columns, got shape {order.shape}")
            self.order = order
        self.queue = 0
        self.state, obs = reset(self.scene, self._next_cols(self.batch), self.params)
        self.phi = self.features(obs)
        return self.phi.copy()

    def restart_slots(self, slots: np.ndarray, cols: np.ndarray | None = None) -> np.ndarray:
        """Restart ``slots`` with the next queue items (or the given ``cols``); their features ``[len(slots), F]``."""
        slots = np.asarray(slots, np.int64)
        if slots.size == 0:
            return np.zeros((0, self.features.dim), np.uint8)
        new_cols = self._next_cols(slots.size) if cols is None else np.asarray(cols, np.int64)
        assert self.state is not None, "EpisodeSlots.restart_slots before restart()"
        self.state, fresh_obs = restart_slots(self.scene, self.state, slots, new_cols, self.params)
        fresh = self.features(fresh_obs)
        self.phi[slots] = fresh
        return fresh.copy()

    def step(self, actions: np.ndarray) -> SlotStep:
        """One decision of every slot: ``actions [B]`` ints in [0, 35). No restart happens here."""
        if self.state is None:
            raise RuntimeError("EpisodeSlots.step before restart()")
        actions = check_actions(actions, self.batch)
        prev = self.state
        self.state, obs = step_decision(self.scene, prev, actions, self.params, events=self.features.events)
        phi = self.features(obs)
        ended = self.state.done & ~prev.done
        if self.reward_fn is None:
            reward = np.zeros(self.batch, np.float32)
        else:
            r = self.reward_fn(self.features.states(phi, obs),
                               Transition(prev, self.state, obs, actions, self.phi))
            r = r * transition_weight(self.state, self.gamma, self.params.control_every)
            reward = np.where(prev.done, 0.0, r).astype(np.float32)
        reason = np.where(prev.done, Reason.RUNNING, self.state.reason).astype(np.int8)
        terminated = ended & ((reason == Reason.GOAL) | (reason == Reason.COLLISION))
        self.phi = phi
        return SlotStep(features=phi.copy(), reward=reward, terminated=terminated, truncated=ended & ~terminated,
                        reason=reason, col=prev.col.copy())

    # ------------------------------------------------------------------ checkpoint
    def state_dict(self) -> dict:
        """Queue position and order and the in-flight episodes (tensors and ints: loadable with weights_only)."""
        return {
            "queue": int(self.queue),
            "order": torch.from_numpy(self.order.copy()),
            "env_state": {f.name: torch.from_numpy(np.array(getattr(self.state, f.name))) for f in fields(EnvState)},
        }

    def load_state_dict(self, sd: dict) -> None:
        self.queue = int(sd["queue"])
        self.order = sd["order"].numpy().astype(np.int64)
        self.state = EnvState(**{f.name: sd["env_state"][f.name].numpy().copy() for f in fields(EnvState)})
        if self.state.batch != self.batch:
            raise ValueError(f"slot state has {self.state.batch} episodes, expected {self.batch}")
        # The observation of the in-flight episodes is a pure function of their state.
        _, obs = take(self.scene, self.state, np.arange(self.batch))
        self.phi = self.features(obs)
