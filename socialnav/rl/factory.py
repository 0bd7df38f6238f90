"""The policy solver ``rl.solver`` names, built (the solvers import :mod:`socialnav.rl.solver`, so the choice lives
apart from the interface)."""

from __future__ import annotations

import numpy as np
import torch

from socialnav.config import RlConfig
from socialnav.data.scene import Scene
from socialnav.env.replay import EnvParams
from socialnav.features.core import FeatureSet
from socialnav.rl.networks import PolicyNet
from socialnav.rl.slots import RewardFn
from socialnav.rl.solver import PolicySolver


def make_solver(scene: Scene, cols: np.ndarray, params: EnvParams, features: FeatureSet, policy: PolicyNet,
                cfg: RlConfig, reward_fn: RewardFn, rng: np.random.Generator,
                device: str | torch.device = "cpu", batch: int | None = None,
                order: np.ndarray | None = None) -> PolicySolver:
    """The solver ``cfg.solver`` names (``sb3_ppo`` needs the sb3 extra); ``batch`` slots cycling over ``order``
    (default: one per column, in order)."""
    if cfg.solver == "sb3_ppo":
        from socialnav.rl.sb3_ppo import SB3PPO

        return SB3PPO(scene, cols, params, features, policy, cfg, reward_fn, rng, batch=batch, order=order,
                      device=device)
    from socialnav.rl.a2c import A2C

    return A2C(scene, cols, params, features, policy, cfg, reward_fn, rng, batch=batch, order=order, device=device)
