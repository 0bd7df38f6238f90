"""The rewards of the inner RL problem: the learned one (MEDIRL) and the RL baseline's hand-made one.

A reward function is a :data:`~socialnav.rl.slots.RewardFn`: the reward of the states the B episodes
reach at a decision, from their state vectors (features + terminal bits) and, for rewards that need
positions, the transition. A2C, SB3 PPO (through :class:`~socialnav.rl.slots.EpisodeSlots`) and the
Gymnasium adapter all use these.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from socialnav.config import RlConfig
from socialnav.features.core import RowTable
from socialnav.rl.networks import RewardNet
from socialnav.rl.slots import RewardFn, Transition


def learned_reward(net: RewardNet, device: str | torch.device = "cpu") -> RewardFn:
    """R_θ(φ(s)) of the reached state vectors. The net is read at call time, so updates apply at once: each
    distinct state's reward is kept only while the net's weights are those it was computed with (every in-place
    change of a parameter, an optimiser step or a load, moves its version counter), so a batch pays only for the
    states not met since the last reward update."""
    table: RowTable | None = None
    rewards = np.zeros(0, np.float32)
    key: tuple = ()

    def reward(vectors: np.ndarray, transition: Transition | None = None) -> np.ndarray:
        nonlocal table, rewards, key
        now = tuple((p._version, p.data_ptr()) for p in net.parameters())
        if table is None or table.dim != vectors.shape[1]:
            table = RowTable(vectors.shape[1], capacity=4 * max(vectors.shape[0], 256))
        if now != key:
            table.clear()
            key = now
        start = table.count
        index = table.add(np.asarray(vectors, np.uint8))
        if table.count > start:
            if rewards.size < table.capacity:
                rewards = np.concatenate([rewards, np.zeros(table.capacity - rewards.size, np.float32)])
            with torch.no_grad():
                x = torch.from_numpy(table.distinct[start:]).to(device=device, dtype=torch.float32)
                rewards[start:table.count] = net(x).cpu().numpy().astype(np.float32)
        return rewards[index]

    return reward


def handcrafted_reward(cfg: RlConfig) -> RewardFn:
    """The RL baseline's reward (docs/method.md §4, paper Sec. V-D).

    ``goal_reward`` at the goal, ``collision_reward`` on a collision, otherwise
    ``progress_reward`` × the step's decrease of the Euclidean distance to the goal (m;
    negative when moving away).
    """

    def reward(vectors: np.ndarray, transition: Transition) -> np.ndarray:
        prev, new = transition.prev, transition.state
        d_prev = np.hypot(prev.goal[:, 0] - prev.pos[:, 0], prev.goal[:, 1] - prev.pos[:, 1])
        d_new = np.hypot(new.goal[:, 0] - new.pos[:, 0], new.goal[:, 1] - new.pos[:, 1])
        r = cfg.progress_reward * (d_prev - d_new)
        r = np.where(vectors[:, -1] > 0, cfg.collision_reward, r)
        r = np.where(vectors[:, -2] > 0, cfg.goal_reward, r)
        return r.astype(np.float32)

    return reward


def handcrafted_state_reward(cfg: RlConfig) -> Callable[[np.ndarray], np.ndarray]:
    """The part of the handcrafted reward that depends on the state vector alone (terminal bits).

    Used to report the RL baseline's return over counted SVF states, which carry no positions.
    """

    def reward(vectors: np.ndarray) -> np.ndarray:
        r = np.where(vectors[:, -1] > 0, cfg.collision_reward, 0.0)
        return np.where(vectors[:, -2] > 0, cfg.goal_reward, r).astype(np.float32)

    return reward
