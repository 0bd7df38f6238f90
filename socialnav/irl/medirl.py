"""Deterministic MEDIRL (docs/method.md §4, paper Sec. III–IV-A, Algorithm 1).

The maths is in two pure functions (:func:`reward_loss`, :func:`return_per_episode`); a small
class, :class:`Medirl`, owns the reward net and its SGD optimiser, the policy, and the policy
solver (``rl.solver``: A2C or SB3 PPO); :func:`train` runs the iterations with a checkpoint and
a history row after each, and resumes a run folder from its last checkpoint.

Iteration k ≥ 1:
  1. ``irl.rl_updates_per_iter`` A2C updates on the current reward (policy warm-started; with
     ``rl.solver: sb3_ppo`` as many PPO iterations, the same n_steps · B environment steps each);
  2. the agent SVF μ_π: one greedy (argmax) lock-step rollout from every training
     pedestrian's start (Eq. 5), counted with absorbing padding to H_p like the expert's;
  3. one SGD step of the reward net on Σ_s R_θ(s)(μ_π(s) − μ_D(s)) over the union of the
     visited states, whose gradient is Eq. 3: it raises the reward of states the expert
     visits more than the agent and lowers the others.
Iteration 0 is the untrained starting point: steps 2 only (no A2C update, no reward update),
so ``history.tsv`` starts with the SVF difference of the initial policy.

Checkpoint k holds the policy that produced row k's SVF difference and the reward net
*after* iteration k's update (what iteration k + 1 trains on), so a run resumed from
checkpoint k continues exactly where the uninterrupted run was.

The RL baseline (``learn_reward=False``) runs the same loop with the handcrafted reward and
no reward update; its SVF difference is still logged, so selection works the same way.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, cast

import numpy as np
import torch

from socialnav.config import IrlConfig, RlConfig
from socialnav.data.scene import Scene
from socialnav.demos.expert import ExpertData
from socialnav.demos.svf import StateTrajectories, align
from socialnav.env.replay import EnvParams
from socialnav.errors import InputError
from socialnav.features.core import FeatureSet
from socialnav.rl.factory import make_solver
from socialnav.rl.networks import RewardNet
from socialnav.rl.rewards import handcrafted_reward, handcrafted_state_reward, learned_reward
from socialnav.training import (  # noqa: F401 - Diverged, check_finite, return_per_episode, train: importable here
    POLICY_KEYS,
    Diverged,
    TrainerBase,
    check_finite,
    hint,
    load_solver_state,
    outcome_row,
    return_per_episode,
    solver_state,
    suspect,
    train,
)

if TYPE_CHECKING:
    from socialnav.rl.slots import Transition


def reward_loss(reward_net: RewardNet, states: torch.Tensor, mu_agent: torch.Tensor,
                mu_expert: torch.Tensor) -> torch.Tensor:
    """Σ_s R_θ(s)·(μ_π(s) − μ_D(s)) over aligned states ``[U, F + 2]`` (its θ-gradient is Eq. 3)."""
    return (reward_net(states) * (mu_agent - mu_expert)).sum()


class Medirl(TrainerBase):
    """One MEDIRL (or RL-baseline) run on one scene: reward net + SGD, policy + A2C (Adam), RNG state.

    Args:
        scene: the training scene; ``expert`` its demonstrations (training columns = ``expert.cols``).
        params: environment constants; ``features`` the feature set of ``expert``.
        irl, rl: the irl and rl params sections.
        learn_reward: True for MEDIRL, False for the RL baseline (handcrafted reward, no reward update).
        rng: draws the A2C actions; ``generator`` the initial weights (policy first, then the reward net).
    """

    def __init__(self, scene: Scene, expert: ExpertData, params: EnvParams, features: FeatureSet, irl: IrlConfig,
                 rl: RlConfig, *, learn_reward: bool, rng: np.random.Generator, generator: torch.Generator,
                 device: str | torch.device = "cpu", pool_sample: int | None = None) -> None:
        super().__init__(scene, expert, params, features, rl, rng=rng, generator=generator, device=device,
                         pool_sample=pool_sample)
        self.irl = irl
        dim = features.dim
        self.reward_net: RewardNet | None = None
        self.reward_optimizer: torch.optim.Optimizer | None = None
        if learn_reward:
            self.reward_net = RewardNet(dim + 2, irl.reward_hidden, generator=generator,
                                        output=irl.reward_output).to(self.device)
            opt = torch.optim.Adam if irl.reward_optimizer == "adam" else torch.optim.SGD
            self.reward_optimizer = opt(self.reward_net.parameters(), lr=irl.reward_lr)
            reward_fn = learned_reward(self.reward_net, self.device)
            # learned_reward's function reads no transition (its parameter defaults to None).
            learned = cast("Callable[[np.ndarray, Transition | None], np.ndarray]", reward_fn)
            self.state_reward = lambda v: learned(v, None)
        else:
            reward_fn = handcrafted_reward(rl)
            self.state_reward = handcrafted_state_reward(rl)
        # The policy solver (rl.solver): A2C or SB3 PPO, one interface (socialnav.rl.solver.PolicySolver).
        self.solver = make_solver(scene, self.cols, params, features, self.policy, rl, reward_fn, rng,
                                  device=self.device, **self.solver_slots())

    @property
    def hidden(self) -> dict:
        learned = self.reward_net is not None
        return {"policy": self.rl.hidden, "reward": self.irl.reward_hidden if learned else None,
                "reward_output": self.irl.reward_output if learned else None}

    def agent_trajectories(self, cols: np.ndarray | None = None) -> StateTrajectories:
        """The greedy lock-step rollout of the current policy from every training pedestrian (Eq. 5), or ``cols``."""
        return self.greedy_rollout(cols)

    def reward_update(self, states: np.ndarray, mu_pi: np.ndarray, mu_d: np.ndarray) -> None:
        """``irl.reward_steps`` steps of the reward optimiser on :func:`reward_loss` (+ ``irl.reward_l2`` · ‖W‖²).

        ``states [U, F + 2]``, ``mu_pi [U]``, ``mu_d [U]``: this iteration's agent SVF and the expert's
        on the union of their states, ``align(agent_svf, expert.svf)``.
        """
        assert self.reward_net is not None and self.reward_optimizer is not None   # learn_reward=True
        x = torch.from_numpy(states).to(device=self.device, dtype=torch.float32)
        mu_pi_t, mu_d_t = torch.from_numpy(mu_pi).to(x), torch.from_numpy(mu_d).to(x)
        weights = [p for name, p in self.reward_net.named_parameters() if name.endswith("weight")]
        for _ in range(self.irl.reward_steps):
            loss = reward_loss(self.reward_net, x, mu_pi_t, mu_d_t)
            if self.irl.reward_l2 > 0:
                loss = loss + self.irl.reward_l2 * sum((w * w).sum() for w in weights)
            self.reward_optimizer.zero_grad()
            loss.backward()
            self.reward_optimizer.step()

    def run_iteration(self) -> dict:
        """Run the next iteration (0: evaluation of the initial policy only) and return its history row.

        Raises :class:`Diverged` the first time a loss, the return or a weight is not finite: no
        NaN model is ever written (the checkpoint of this iteration is not saved).
        """
        k = self.iteration + 1
        nan = float("nan")
        losses = (nan, nan, nan)
        if k > 0:
            stats = self.solver.train(self.irl.rl_updates_per_iter)
            losses = (stats.policy_loss, stats.value_loss, stats.entropy)
        cols, expert = self.iteration_sample()                     # every pedestrian, or train.pool_sample's draw
        tr = self.agent_trajectories(cols)
        states, mu_pi, mu_d = align(tr.svf(), expert.svf)           # once per iteration: the row and the update
        row = outcome_row(k, tr, expert, self.state_reward, losses, aligned=(states, mu_pi, mu_d))
        checked = {"mean return": row["mean_return"], "SVF difference": row["svf_diff"]}
        if k > 0 and self.irl.rl_updates_per_iter > 0:   # no update: NaN losses by design
            checked |= {"policy loss": losses[0], "value loss": losses[1], "entropy": losses[2]}
        check_finite(k, checked, self.policy, "policy", hint(suspect("rl", self.rl, *POLICY_KEYS)))
        if k > 0 and self.reward_net is not None:
            self.reward_update(states, mu_pi, mu_d)
            check_finite(k, {}, self.reward_net, "reward net", hint(suspect("irl", self.irl, "reward_lr", "reward_l2")))
        self.iteration = k
        return row

    # ------------------------------------------------------------------ checkpoint
    def own_state(self) -> dict:
        solver = solver_state(self.solver)
        return {"policy_optimizer": solver["policy_optimizer"],
                "reward_optimizer": None if self.reward_optimizer is None else self.reward_optimizer.state_dict(),
                "solver": solver["solver"]}

    def load_own_state(self, sd: dict) -> None:
        if (sd["reward"] is None) != (self.reward_net is None):
            raise InputError("checkpoint and run disagree on whether the reward is learned")
        if self.reward_net is not None:
            self.reward_net.load_state_dict(sd["reward"])
            assert self.reward_optimizer is not None   # set with the reward net
            self.reward_optimizer.load_state_dict(sd["reward_optimizer"])
        load_solver_state(self.solver, sd)
