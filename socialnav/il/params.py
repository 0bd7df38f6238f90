"""``bc``, ``gail``, ``airl``: the imitation learners' parameters (:mod:`socialnav.il.bc`,
:mod:`socialnav.il.adversarial`). Torch-free: the schema (:class:`socialnav.config.Params`) reads it."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from socialnav.config.base import (
    MAX_BATCH,
    MAX_HIDDEN,
    MAX_ITERATIONS,
    MAX_LR,
    MAX_ROLLOUTS,
    MAX_STEPS,
    MAX_UPDATES,
    MAX_WEIGHT,
    Section,
)


class BcConfig(Section):
    """Behaviour cloning, ``bc_*`` (socialnav.il.bc): cross-entropy on the policy's action head."""

    epochs: int = Field(30, ge=1, le=MAX_ITERATIONS, description="most training epochs over the demonstrations (one "
                        "checkpoint each), 1 .. 10000")
    batch_size: int = Field(256, ge=1, le=MAX_BATCH, description="decisions per minibatch, 1 .. 1e6")
    lr: float = Field(1e-3, gt=0, le=MAX_LR, description="Adam learning rate, <= 10")
    holdout: float = Field(0.2, ge=0, lt=1, description="fraction of the training pedestrians held out (drawn by "
                           "the seed) for the early-stopping loss; 0: no held-out set (the training loss instead)")
    patience: int = Field(5, ge=1, le=MAX_ITERATIONS, description="stop after this many epochs without a lower "
                          "held-out loss, 1 .. 10000")


class AdversarialConfig(Section):
    """What GAIL and AIRL share (socialnav.il.adversarial): the budget, the discriminator's steps, the samples."""

    iterations: int = Field(10, ge=1, le=MAX_ITERATIONS, description="iterations: solver updates, then agent "
                            "rollouts, then discriminator steps, 1 .. 10000 (a checkpoint each)")
    rl_updates_per_iter: int = Field(60, ge=0, le=MAX_UPDATES, description="policy-solver updates (rl.solver) per "
                                     "iteration, 0 .. 100000")
    disc_steps: int = Field(10, ge=1, le=MAX_STEPS, description="discriminator gradient steps per iteration (full "
                            "batch), 1 .. 10000")
    disc_l2: float = Field(0.0, ge=0, le=MAX_WEIGHT, description="L2 penalty on the discriminator's weights, <= 1e4")
    agent_rollouts: int = Field(1, ge=1, le=MAX_ROLLOUTS, description="sampled lock-step rollouts of every "
                                "training pedestrian per iteration: the agent's samples for the discriminator, "
                                "1 .. 100 (each as long as MEDIRL's SVF rollout; their states are kept)")


class GailConfig(AdversarialConfig):
    """GAIL, ``gail_*`` (socialnav.il.adversarial, Ho & Ermon 2016): a state-only discriminator D(s)."""

    disc_hidden: int = Field(256, ge=1, le=MAX_HIDDEN, description="discriminator hidden units, 1 .. 4096")
    disc_lr: float = Field(0.01, gt=0, le=MAX_LR, description="Adam learning rate of the discriminator, <= 10")
    reward: Literal["positive", "logit"] = Field(
        "positive", description="policy reward of a reached state: positive = -log(1 - D) (>= 0; states only the "
        "agent visits pay ~0); logit = log D - log(1 - D) (they pay < 0, which can trap the agent before the states "
        "between its start and the expert's, socialnav.il.adversarial)")


class AirlConfig(AdversarialConfig):
    """AIRL, ``airl_*`` (socialnav.il.adversarial, Fu et al. 2018): f = g(s) + gamma h(s') - h(s); its
    discriminator is g and h."""

    reward_hidden: int = Field(256, ge=1, le=MAX_HIDDEN, description="hidden units of g(s), the learned reward, "
                               "1 .. 4096")
    shaping_hidden: int = Field(256, ge=1, le=MAX_HIDDEN, description="hidden units of the shaping term h(s), "
                                "1 .. 4096")
    reward_output: Literal["tanh", "linear"] = Field(
        "tanh", description="output of g and h: tanh (bounded in (-1, 1) like MEDIRL's reward, docs/method.md §4) or "
        "linear (unbounded, Fu et al.)")
    disc_lr: float = Field(1e-3, gt=0, le=MAX_LR, description="Adam learning rate of g and h, <= 10")
    entropy_weight: float = Field(0.1, ge=0, le=MAX_WEIGHT, description="weight of -log pi(a|s) in the policy's reward "
                                  "(<= 1e4) "
                                  "f(s, s') - w log pi(a|s): 1 = Fu et al.'s log D - log(1 - D); 0 = f alone (the "
                                  "solver's rl.entropy_coef applies either way)")
