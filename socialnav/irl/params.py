"""``irl``: deterministic MEDIRL's parameters (its trainer: :mod:`socialnav.irl.medirl`). Torch-free: the schema
(:class:`socialnav.config.Params`) reads it."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from socialnav.config.base import (
    MAX_HIDDEN,
    MAX_ITERATIONS,
    MAX_LR,
    MAX_STEPS,
    MAX_UPDATES,
    MAX_WEIGHT,
    Section,
)


class IrlConfig(Section):
    """Deterministic MEDIRL (docs/method.md §4)."""

    iterations: int = Field(100, ge=1, le=MAX_ITERATIONS, description="IRL iterations (reward updates), 1 .. 10000 "
                            "(a checkpoint each)")
    rl_updates_per_iter: int = Field(6, ge=0, le=MAX_UPDATES, description="A2C updates before each SVF rollout, "
                                     "0 .. 100000")
    reward_lr: float = Field(0.005, gt=0, le=MAX_LR, description="SGD learning rate of the reward net, <= 10 "
                             "(paper: 5e-4 over 72 h; at 10 iterations 5e-4 moves the reward by ~3e-4 per iteration)")
    reward_hidden: int = Field(256, ge=1, le=MAX_HIDDEN, description="reward net hidden units, 1 .. 4096")
    reward_output: Literal["tanh", "linear"] = Field("tanh", description="reward net output: tanh (bounded, "
                                                     "docs/method.md §4) or linear (scale held by reward_l2)")
    reward_optimizer: Literal["sgd", "adam"] = Field("sgd", description="optimiser of the reward net")
    reward_steps: int = Field(1, ge=1, le=MAX_STEPS, description="reward-net gradient steps per IRL iteration (same "
                              "SVFs), 1 .. 10000")
    reward_l2: float = Field(0.0, ge=0, le=MAX_WEIGHT, description="L2 penalty on the reward net's weights (added to "
                             "Eq. 3's loss), <= 1e4")
