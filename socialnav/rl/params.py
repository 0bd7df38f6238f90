"""``rl``: the policy solver's parameters (A2C, :mod:`socialnav.rl.a2c`; SB3 PPO, :mod:`socialnav.rl.sb3_ppo`).
Torch-free: the schema (:class:`socialnav.config.Params`) reads it."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from socialnav.config.base import (
    MAX_HIDDEN,
    MAX_LR,
    MAX_WEIGHT,
    Section,
)


class RlConfig(Section):
    """Batched A2C policy solver (docs/method.md §4)."""

    lr: float = Field(1e-3, gt=0, le=MAX_LR, description="Adam learning rate, <= 10 (paper: 1e-4, for a 72 h budget)")
    hidden: int = Field(256, ge=1, le=MAX_HIDDEN, description="shared hidden units, 1 .. 4096")
    gamma: float | None = Field(None, gt=0, le=1, description="discount per decision; null: from horizon_s "
                                "(0.99 per 1/25 s step lets the absorbing tail weight terminal rewards 100x and "
                                "A2C does not learn; see docs/ablations.md)")
    horizon_s: float | None = Field(8.0, gt=0, le=1e6, description="discount as a time horizon, s (<= 1e6): "
                                    "gamma = 1 - decision interval / horizon_s (0.95 at 2.5 Hz), so it keeps its "
                                    "meaning when env.control_every changes; null: use gamma")
    gae_lambda: float = Field(1.0, ge=0, le=1, description="GAE(lambda) of the advantages (1: n-step returns)")
    n_steps: int = Field(16, ge=1, le=10_000, description="rollout length per update, decisions (n-step returns), "
                         "1 .. 10000 (sizes the rollout buffers)")
    entropy_coef: float = Field(0.01, ge=0, le=MAX_WEIGHT, description="entropy bonus weight, <= 1e4")
    value_coef: float = Field(0.5, ge=0, le=MAX_WEIGHT, description="value loss weight, <= 1e4")
    max_grad_norm: float = Field(0.5, gt=0, description="gradient-norm clip")
    goal_reward: float = Field(1.0, description="rl baseline: reward at the goal")
    collision_reward: float = Field(-1.0, description="rl baseline: reward at a collision")
    progress_reward: float = Field(1.0, description="rl baseline: reward per metre of decrease of the distance "
                                   "to the goal (docs/method.md §4: 0.001; too weak to learn, see docs/ablations.md)")
    solver: Literal["a2c", "sb3_ppo"] = Field(
        "a2c", description="policy solver of the RL baseline and of MEDIRL's inner loop: a2c (ours) or sb3_ppo "
        "(Stable-Baselines3 PPO on the same slots, rewards and PolicyNet; the sb3 extra). One update of either "
        "takes n_steps decisions x B slots of environment steps (socialnav.rl.sb3_ppo)")
    ppo_epochs: int = Field(4, ge=1, le=1000, description="sb3_ppo: optimisation epochs over each rollout, 1 .. 1000")
    ppo_minibatches: int = Field(4, ge=1, le=100_000, description="sb3_ppo: minibatches per epoch (size n_steps x B "
                                 "/ this), 1 .. 100000")
    ppo_clip_range: float = Field(0.2, gt=0, description="sb3_ppo: PPO's clip range of the probability ratio")

    @model_validator(mode="before")
    @classmethod
    def _one_discount(cls, data: object) -> object:
        if isinstance(data, dict) and data.get("gamma") is not None:
            if data.get("horizon_s") is not None:
                raise ValueError("set rl.gamma or rl.horizon_s, not both (the other one: null)")
            data = {**data, "horizon_s": None}        # an explicit gamma replaces the default horizon
        return data

    @model_validator(mode="after")
    def _some_discount(self) -> RlConfig:
        if self.horizon_s is None and self.gamma is None:
            raise ValueError("set rl.gamma (per decision) or rl.horizon_s (seconds)")
        return self

    def discount(self, decision_dt: float) -> float:
        """gamma per decision of ``decision_dt`` seconds (from horizon_s when it is set)."""
        if self.horizon_s is None:
            assert self.gamma is not None   # _some_discount: one of the two is set
            return self.gamma
        return max(0.0, 1.0 - decision_dt / self.horizon_s)
