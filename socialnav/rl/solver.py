"""The policy-solver interface: what MEDIRL (and the RL baseline) asks of the solver of its inner RL problem.

Two solvers implement it on the same lock-step slots, rewards and :class:`~socialnav.rl.networks.PolicyNet`:
:class:`socialnav.rl.a2c.A2C` (ours) and :class:`socialnav.rl.sb3_ppo.SB3PPO` (Stable-Baselines3's PPO);
``rl.solver`` picks one (:func:`socialnav.rl.factory.make_solver`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import torch

from socialnav.rl.networks import PolicyNet


@dataclass(frozen=True)
class SolverStats:
    """Means over the updates of one :meth:`PolicySolver.train` call, and the training episodes that ended in it.

    The losses are the solver's own (A2C: policy-gradient, value and entropy terms; PPO: clipped
    surrogate, value loss, entropy); the history writes them as ``solver_policy_loss``,
    ``solver_value_loss`` and ``solver_entropy``.
    """

    policy_loss: float
    value_loss: float
    entropy: float
    episodes: int
    goals: int
    collisions: int
    timeouts: int


class PolicySolver(Protocol):
    """A solver that improves ``policy`` in place on B lock-step training episodes (``batch``)."""

    policy: PolicyNet
    batch: int

    def train(self, n_updates: int) -> SolverStats:
        """``n_updates`` updates, each ``rl.n_steps`` decisions of every slot then the solver's gradient steps."""

    def state_dict(self) -> dict:
        """Everything a resumed run needs (optimiser under ``"optimizer"``, slots, RNG states): tensors and numbers."""

    def load_state_dict(self, sd: dict) -> None: ...


def rng_state(rng: np.random.Generator, generator: torch.Generator) -> dict:
    """The ``rng`` entry of every trainer's checkpoint: the numpy and torch generators' states."""
    return {"numpy": rng.bit_generator.state, "torch": generator.get_state()}


def load_rng_state(rng: np.random.Generator, generator: torch.Generator, state: dict) -> None:
    """Restore what :func:`rng_state` saved, so a resumed run draws what the uninterrupted one would."""
    rng.bit_generator.state = state["numpy"]
    generator.set_state(state["torch"])
