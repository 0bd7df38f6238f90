"""The trainer protocol :func:`socialnav.training.train` drives, the members every trainer shares, and the checks
that keep a diverged model from being written."""

from __future__ import annotations

from typing import Protocol

import numpy as np
import torch
from pydantic import BaseModel

from socialnav.config import RlConfig
from socialnav.data.scene import Scene
from socialnav.demos.expert import ExpertData
from socialnav.demos.svf import StateTrajectories
from socialnav.env.replay import EnvParams
from socialnav.errors import InputError
from socialnav.features.core import FeatureSet
from socialnav.rl.networks import PolicyNet, RewardNet
from socialnav.rl.solver import PolicySolver, load_rng_state, rng_state
from socialnav.training.rows import greedy_rollout


class Trainer(Protocol):
    """One training run in memory (:func:`train` checkpoints and resumes it)."""

    features: FeatureSet
    expert: ExpertData        # the demonstrations (training columns: ``expert.cols``)
    policy: PolicyNet
    reward_net: RewardNet | None   # the learned reward (MEDIRL's R, AIRL's g; the checkpoint's ``reward``)
    iteration: int            # the last completed iteration (−1 before the first)

    @property
    def dims(self) -> dict: ...

    @property
    def hidden(self) -> dict: ...

    @property
    def stopped(self) -> bool:
        """The run ends before its budget (behaviour cloning's early stopping); False for the others."""
        ...

    def run_iteration(self) -> dict:
        """The next iteration; its history row (``socialnav.artifacts.HISTORY_COLUMNS``, then its own)."""
        ...

    def state_dict(self) -> dict: ...

    def load_state_dict(self, sd: dict) -> None: ...


class Diverged(InputError):
    """Training produced a non-finite loss, return or weight (too large a learning rate, usually)."""


# The rl keys that can make the policy diverge, each named by a divergence message when it is the one set highest.
POLICY_KEYS = ("lr", "entropy_coef", "value_coef")


def suspect(section: str, cfg: BaseModel, *keys: str) -> tuple[str, float]:
    """The key of ``cfg`` (params section ``section``) that stands furthest above its default, as a ratio (a zero
    default: the value itself), with that ratio: what a divergence hint names, so that a huge L2 or entropy weight
    is named as itself and not as the learning rate beside it."""
    def ratio(key: str) -> float:
        value, default = float(getattr(cfg, key)), type(cfg).model_fields[key].default
        return value / default if default else value

    key = max(keys, key=ratio)
    return f"{section}.{key}", ratio(key)


def hint(*suspects: tuple[str, float]) -> str:
    """The ``(key, ratio)`` of :func:`suspect` most above its default: the key a divergence message says to lower."""
    return max(suspects, key=lambda s: s[1])[0]


def check_finite(iteration: int, values: dict[str, float], net: torch.nn.Module, what: str, lower: str) -> None:
    """Raise :class:`Diverged` naming the first non-finite value or parameter of ``net``; ``lower`` is the key
    the message says to lower (:func:`hint`)."""
    bad = [name for name, v in values.items() if not np.isfinite(v)]
    bad += [f"{what} weight {name}" for name, p in net.named_parameters() if not torch.isfinite(p).all()]
    if bad:
        raise Diverged(f"iteration {iteration}: {bad[0]} is not finite; training stopped before writing this "
                       f"iteration's checkpoint (lower {lower}?)")


def check_expert(expert: ExpertData, features: FeatureSet) -> None:
    """InputError unless ``expert`` holds demonstrations in ``features``."""
    if expert.feature_set != features.name or expert.dim != features.dim:
        raise InputError(f"expert features are {expert.feature_set} (dim {expert.dim}), but training uses "
                         f"{features.name} (dim {features.dim})")



def solver_state(solver: PolicySolver) -> dict:
    """A policy solver's checkpoint keys: ``policy_optimizer`` and ``solver`` (its queue and episodes in flight,
    A2C's or PPO's; format 1 called it ``a2c``)."""
    state = solver.state_dict()
    return {"policy_optimizer": state.pop("optimizer"), "solver": state}


def load_solver_state(solver: PolicySolver, sd: dict) -> None:
    """Restore what :func:`solver_state` stored."""
    solver.load_state_dict({"optimizer": sd["policy_optimizer"], **sd["solver"]})



class TrainerBase:
    """The members every trainer shares, and its checkpoint skeleton.

    Builds, in this order (the initial weights are drawn from ``generator``): the expert check, then the policy
    ``PolicyNet(features.dim, rl.hidden)``; a subclass builds its own nets after it. A checkpoint's trainer keys
    are ``iteration``, ``policy``, ``reward`` (:meth:`reward_state`), the subclass's :meth:`own_state` and ``rng``,
    in that order (same run, same bytes).
    """

    reward_net: RewardNet | None = None

    def __init__(self, scene: Scene, expert: ExpertData, params: EnvParams, features: FeatureSet, rl: RlConfig, *,
                 rng: np.random.Generator, generator: torch.Generator, device: str | torch.device = "cpu",
                 pool_sample: int | None = None) -> None:
        check_expert(expert, features)
        self.scene, self.expert, self.params, self.features = scene, expert, params, features
        self.rl, self.rng, self.generator = rl, rng, generator
        self.device = torch.device(device)
        self.cols = np.asarray(expert.cols, np.int64)
        self.iteration = -1  # the last completed iteration
        self.policy = PolicyNet(features.dim, rl.hidden, generator=generator).to(self.device)
        # train.pool_sample: a pool larger than N costs what N pedestrians do (solver slots, iteration samples).
        self.pool_sample = pool_sample if pool_sample is not None and self.cols.size > pool_sample else None

    @property
    def dims(self) -> dict:
        return {"features": self.features.dim, "state": self.features.dim + 2}

    @property
    def hidden(self) -> dict:
        return {"policy": self.rl.hidden, "reward": None, "reward_output": None}

    @property
    def stopped(self) -> bool:
        """The run ends before its budget (early stopping); False unless a trainer says otherwise."""
        return False

    def greedy_rollout(self, cols: np.ndarray | None = None) -> StateTrajectories:
        """The greedy lock-step rollout of the current policy from every training pedestrian (Eq. 5), or from
        ``cols`` (an :meth:`iteration_sample`)."""
        return greedy_rollout(self.scene, self.cols if cols is None else cols, self.params, self.features,
                              self.policy, self.device)

    def solver_slots(self) -> dict:
        """``make_solver``'s ``batch`` and ``order``: ``{}`` (one slot per training pedestrian, in order) unless
        ``train.pool_sample`` caps the pool; then N slots cycling over the pool in an order drawn by the seed."""
        if self.pool_sample is None:
            return {}
        return {"batch": self.pool_sample, "order": self.rng.permutation(self.cols)}

    def iteration_sample(self) -> tuple[np.ndarray, ExpertData]:
        """The training columns of this iteration's rollouts and their demonstrations: every one, or (under
        ``train.pool_sample``) N of them drawn afresh by the seed, in pool order, their SVF renormalised."""
        if self.pool_sample is None:
            return self.cols, self.expert
        keep = np.zeros(self.cols.size, bool)
        keep[self.rng.choice(self.cols.size, size=self.pool_sample, replace=False)] = True
        sample = self.expert.only(keep)
        return sample.cols, sample

    # ------------------------------------------------------------------ checkpoint
    def reward_state(self) -> dict | None:
        """The checkpoint's ``reward``: the state of the method's learned reward net, None without one."""
        return None if self.reward_net is None else self.reward_net.state_dict()

    def own_state(self) -> dict:
        """The trainer's own checkpoint keys (optimisers, solver, early-stopping state)."""
        raise NotImplementedError

    def load_own_state(self, sd: dict) -> None:
        """Restore what :meth:`own_state` stored (``sd`` is the whole checkpoint)."""
        raise NotImplementedError

    def state_dict(self) -> dict:
        return {"iteration": self.iteration, "policy": self.policy.state_dict(), "reward": self.reward_state(),
                **self.own_state(), "rng": rng_state(self.rng, self.generator)}

    def load_state_dict(self, sd: dict) -> None:
        self.policy.load_state_dict(sd["policy"])
        self.load_own_state(sd)
        load_rng_state(self.rng, self.generator, sd["rng"])
        self.iteration = int(sd["iteration"])
