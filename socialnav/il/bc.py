"""Behaviour cloning (``bc_risk``, ``bc_risk_ext``): the policy net fitted to the expert's actions.

Data (:mod:`socialnav.il.demos`): every stepped decision of the demonstrations, its features φ(s)
(those of the expert SVF, docs/method.md §4) and the expert's action there (the velocity adapter of
docs/method.md §5 applied to the expert's heading and speed at the next decision). The training
pedestrians are split, by the seed, into a fitting set and a held-out set of ``bc.holdout`` of them.

Iteration 0 is the untrained policy; iteration k ≥ 1 is one epoch over the fitting set in shuffled
minibatches of ``bc.batch_size`` (Adam, ``bc.lr``), minimising the cross-entropy of
:class:`~socialnav.rl.networks.PolicyNet`'s action head (its value head is not trained). Every row
logs both losses and accuracies and, from the greedy rollout of every training pedestrian, the same
columns as MEDIRL (SVF difference, goal / collision / timeout rates). Training stops after
``bc.patience`` epochs without a lower held-out loss (early stopping) or at ``bc.epochs``; `select`
keeps the checkpoint with the lowest held-out loss (``bc_val_loss``), behaviour cloning's own rule.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import torch
from torch.nn import functional as F

from socialnav.config import BcConfig, RlConfig
from socialnav.data.scene import Scene
from socialnav.demos.expert import ExpertData
from socialnav.env.replay import EnvParams
from socialnav.features.core import FeatureSet
from socialnav.il.demos import demonstrations
from socialnav.training import TrainerBase, check_finite, outcome_row

NAN3 = (math.nan, math.nan, math.nan)


def split_pedestrians(n: int, holdout: float, rng: np.random.Generator) -> np.ndarray:
    """``[n]`` bool, True for the held-out pedestrians: round(holdout · n) of them drawn by ``rng`` (at least one
    and at most n − 1 when holdout > 0 and n ≥ 2; none when holdout is 0)."""
    k = 0 if holdout <= 0 or n < 2 else min(max(int(round(holdout * n)), 1), n - 1)
    held = np.zeros(n, bool)
    held[rng.permutation(n)[:k]] = True
    return held


class BehaviourCloning(TrainerBase):
    """Behaviour cloning on one training scene (the :class:`~socialnav.training.Trainer` protocol).

    Args:
        scene: the training scene; ``expert`` its demonstrations (training columns = ``expert.cols``).
        params, features: environment constants and the feature set of ``expert``.
        bc: the bc params section; ``rl`` gives the policy's hidden width (``rl.hidden``).
        rng: draws the held-out pedestrians, then the minibatch order; ``generator`` the initial weights.
    """

    def __init__(self, scene: Scene, expert: ExpertData, params: EnvParams, features: FeatureSet, bc: BcConfig,
                 rl: RlConfig, *, rng: np.random.Generator, generator: torch.Generator,
                 device: str | torch.device = "cpu", pool_sample: int | None = None) -> None:
        super().__init__(scene, expert, params, features, rl, rng=rng, generator=generator, device=device,
                         pool_sample=pool_sample)
        self.bc = bc              # behaviour cloning learns no reward: reward_net stays None
        self.optimizer = torch.optim.Adam(self.policy.parameters(), lr=bc.lr)
        self.demos = demonstrations(scene, expert, params, features)
        held = split_pedestrians(self.cols.size, bc.holdout, rng)
        assert self.demos.actions is not None   # collect_states records the actions
        decided = self.demos.actions >= 0
        fit = decided & ~held[self.demos.episode]
        val = decided & held[self.demos.episode] if held.any() else fit
        x = torch.from_numpy(self.demos.states[:, :features.dim]).to(self.device, torch.float32)
        y = torch.from_numpy(self.demos.actions).to(self.device)
        self.fit_x, self.fit_y = x[torch.from_numpy(fit)], y[torch.from_numpy(fit)]
        self.val_x, self.val_y = x[torch.from_numpy(val)], y[torch.from_numpy(val)]
        self.held_out = held
        self.best_loss, self.best_iteration = math.inf, -1

    @property
    def stopped(self) -> bool:
        """Early stopping: ``bc.patience`` epochs since the lowest held-out loss."""
        return self.iteration - self.best_iteration >= self.bc.patience

    @torch.no_grad()
    def _loss(self, x: torch.Tensor, y: torch.Tensor) -> tuple[float, float]:
        """Mean cross-entropy (nats) and accuracy of the action head on ``x [n, F]``, ``y [n]``."""
        if y.numel() == 0:
            return math.nan, math.nan
        logits, _ = self.policy(x)
        return float(F.cross_entropy(logits, y)), float((logits.argmax(-1) == y).float().mean())

    def epoch(self) -> None:
        """One pass over the fitting set in minibatches drawn by ``rng``."""
        n, size = self.fit_y.numel(), self.bc.batch_size
        order = torch.from_numpy(self.rng.permutation(n)).to(self.device)
        for start in range(0, n, size):
            idx = order[start:start + size]
            logits, _ = self.policy(self.fit_x[idx])
            loss = F.cross_entropy(logits, self.fit_y[idx])
            self.optimizer.zero_grad()
            loss.backward()
            self.optimizer.step()

    def run_iteration(self) -> dict:
        """The next epoch (0: the untrained policy) and its history row; :class:`~socialnav.training.Diverged`
        the first time a loss or weight is not finite."""
        k = self.iteration + 1
        if k > 0:
            self.epoch()
        fit_loss, fit_acc = self._loss(self.fit_x, self.fit_y)
        val_loss, val_acc = self._loss(self.val_x, self.val_y)
        cols, expert = self.iteration_sample()
        tr = self.greedy_rollout(cols)
        row = outcome_row(k, tr, expert, None, NAN3)
        row |= {"bc_train_loss": fit_loss, "bc_val_loss": val_loss, "bc_train_accuracy": fit_acc,
                "bc_val_accuracy": val_acc}
        check_finite(k, {"BC training loss": fit_loss, "BC held-out loss": val_loss, "SVF difference":
                         row["svf_diff"]}, self.policy, "policy", "bc.lr")
        if val_loss < self.best_loss:
            self.best_loss, self.best_iteration = val_loss, k
        self.iteration = k
        return row

    # ------------------------------------------------------------------ checkpoint
    def own_state(self) -> dict:
        return {"policy_optimizer": copy.deepcopy(self.optimizer.state_dict()),   # Adam updates it in place
                "bc": {"best_loss": float(self.best_loss), "best_iteration": int(self.best_iteration)}}

    def load_own_state(self, sd: dict) -> None:
        self.optimizer.load_state_dict(sd["policy_optimizer"])
        self.best_loss, self.best_iteration = float(sd["bc"]["best_loss"]), int(sd["bc"]["best_iteration"])
