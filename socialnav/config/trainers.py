"""The trainers' sections (``irl``, ``rl``, ``bc``, ``gail``, ``airl``) and ``train``, which runs them."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, Field, model_validator

from socialnav.config.base import (
    MAX_BATCH,
    MAX_HIDDEN,
    MAX_ITERATIONS,
    MAX_LIST,
    MAX_LR,
    MAX_PEDS,
    MAX_ROLLOUTS,
    MAX_SEED,
    MAX_SEEDS,
    MAX_STEPS,
    MAX_UPDATES,
    MAX_WEIGHT,
    LearnedNames,
    SceneName,
    Section,
    _unique,
)
from socialnav.methods import (
    DEFAULT_LEARNED,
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


class TrainConfig(Section):
    """The train stage: which methods and seeds, where, on what hardware."""

    @model_validator(mode="before")
    @classmethod
    def _moved(cls, data: object) -> object:
        moved = sorted(k for k in ("executor", "workers", "ray_address") if isinstance(data, dict) and k in data)
        if moved:
            raise ValueError(f"train.{moved[0]} is now runner.{moved[0]} (socialnav repro runs every stale stage, "
                             "not only training)")
        return data

    scenes: Annotated[list[SceneName], AfterValidator(_unique("scene"))] = Field(
        default_factory=lambda: ["students003"], min_length=1, max_length=MAX_LIST,
        description="training scenes, their demonstrations pooled (the paper: students003 alone)")
    methods: LearnedNames = Field(default_factory=lambda: list(DEFAULT_LEARNED),
                               min_length=1, max_length=MAX_LIST, description="learned methods to train")
    seeds: Annotated[list[Annotated[int, Field(ge=0, le=MAX_SEED)]], AfterValidator(_unique("seed"))] = Field(
        default_factory=lambda: [0, 1, 2], min_length=1, max_length=MAX_SEEDS,
        description="seeds to train, 1 .. 64 distinct, each 0 .. 2**32 - 1 (>= 3 for intervals across seeds; "
        "the paper: 21); one training stage per method and seed")
    max_peds: int | None = Field(None, ge=1, le=MAX_PEDS, description="use only the first N training pedestrians "
                                 "(tiny runs), 1 .. 1e6")
    device: Literal["cpu", "cuda"] = "cpu"
    num_threads: int = Field(1, ge=1, le=1024, description="torch threads per process, 1 .. 1024 (part of the run "
                             "fingerprint: another number gives other checkpoint bytes)")
    demonstrations: Literal["all", "no_contact"] = Field(
        "all", description="the demonstrations the learned methods train on: all, or no_contact (without the "
        "pedestrians whose own motion touches another disc, the ground truth's collisions; their episodes leave the "
        "agent's training set too); a method with its own choice keeps it (irl_risk_ttc_nc: no_contact)")
    pool_sample: int | None = Field(
        None, ge=1, le=MAX_PEDS, description="null: every training pedestrian in every iteration (the paper). N: "
        "a training pool's cost fixed at N pedestrians: the policy solver runs N lock-step episode slots cycling "
        "over the pool in an order drawn by the seed, and each iteration's greedy (SVF) rollout and the "
        "demonstrations it is compared with are N pedestrians drawn afresh by the seed; a pool of at most N "
        "pedestrians trains exactly as with null, 1 .. 1e6")
    select_by: Literal["svf_diff", "goal_rate"] = Field(
        "svf_diff", description="checkpoint kept per seed of irl_* and rl_risk: smallest SVF difference (paper Sec. "
        "V-B) or highest training goal rate of the greedy SVF rollout (ties: smaller SVF difference); bc_*, gail_* "
        "and airl_* keep theirs (socialnav.methods: lowest held-out loss, highest training goal rate), as does "
        "irl_risk_ttc_nc (goal_rate)")
