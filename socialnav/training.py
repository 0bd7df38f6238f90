"""The training layer: what every trainer shares and the loop that checkpoints and resumes one.

It sits below the trainers (``socialnav.irl.medirl``: MEDIRL and the RL baseline; ``socialnav.il``: behaviour
cloning, GAIL, AIRL) and above what they train with (env, features, the SVF of ``socialnav.irl.svf``, the
policy solvers of ``socialnav.rl``), so no trainer imports another and nothing here imports a trainer:

- :class:`Trainer`: the protocol :func:`train` drives (a registry entry's ``TrainerSpec.factory`` builds one);
- :class:`TrainerBase`: its common members (the expert check, the policy, ``dims``, ``hidden``, ``stopped``)
  and the checkpoint skeleton (``iteration``, ``policy``, ``reward``, the trainer's own state, ``rng``);
- :func:`greedy_rollout`, :func:`outcome_row`, :func:`return_per_episode`: the greedy rollout every history
  row is measured on and the columns every trainer writes (``socialnav.artifacts.HISTORY_COLUMNS``);
- :class:`Diverged` and :func:`check_finite`: no NaN model is ever written;
- :func:`train`: iterations 0 … budget with a checkpoint and a history row after each, resumable.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from typing import Protocol

import numpy as np
import torch
from pydantic import BaseModel

from socialnav.artifacts import RunFolder
from socialnav.config import RlConfig
from socialnav.data.scene import Scene
from socialnav.env.replay import EnvParams, Reason
from socialnav.errors import InputError
from socialnav.features.core import FeatureSet
from socialnav.irl.expert import ExpertData
from socialnav.irl.svf import StateTrajectories, align, collect_states, svf_difference
from socialnav.rl.a2c import greedy_actor
from socialnav.rl.checkpoint import FORMAT, CheckpointFormatError, load_checkpoint, save_checkpoint, verify_checkpoint
from socialnav.rl.networks import PolicyNet, RewardNet
from socialnav.rl.solver import PolicySolver, load_rng_state, rng_state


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


def return_per_episode(trajectories: StateTrajectories, state_reward: Callable[[np.ndarray], np.ndarray]) -> float:
    """Mean over episodes of Σ_t R(s_t) over the H_p counted steps (absorbing padding included, undiscounted)."""
    r = state_reward(trajectories.states).astype(np.float64)
    return float((trajectories.weights * r).sum() / trajectories.horizon.size)


def greedy_rollout(scene: Scene, cols: np.ndarray, params: EnvParams, features: FeatureSet, policy: PolicyNet,
                   device: str | torch.device = "cpu") -> StateTrajectories:
    """The greedy (argmax) lock-step rollout from every training pedestrian: MEDIRL's agent SVF rollout (Eq. 5)."""
    return collect_states(scene, cols, params, features, act=greedy_actor(policy, device))


def outcome_row(iteration: int, tr: StateTrajectories, expert: ExpertData,
                state_reward: Callable[[np.ndarray], np.ndarray] | None,
                solver_losses: tuple[float, float, float],
                aligned: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> dict:
    """The history columns every trainer writes (:data:`socialnav.artifacts.HISTORY_COLUMNS`), from the greedy
    rollout ``tr``: SVF difference to the expert, mean undiscounted return of ``state_reward`` over the counted
    states (NaN without a reward), the outcome rates and the solver's three losses (NaN without a solver).

    ``aligned``: ``align(tr.svf(), expert.svf)`` when the caller has it already (MEDIRL's reward update reads it).
    """
    _, mu_pi, mu_d = align(tr.svf(), expert.svf) if aligned is None else aligned
    ret = float("nan") if state_reward is None else return_per_episode(tr, state_reward)
    return {
        "iteration": iteration, "svf_diff": svf_difference(mu_d, mu_pi), "mean_return": ret,
        "goal_rate": float(np.mean(tr.reason == Reason.GOAL)),
        "collision_rate": float(np.mean(tr.reason == Reason.COLLISION)),
        "timeout_rate": float(np.mean(tr.reason == Reason.TIMEOUT)),
        "solver_policy_loss": solver_losses[0], "solver_value_loss": solver_losses[1],
        "solver_entropy": solver_losses[2],
    }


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


def train(trainer: Trainer, iterations: int, run: RunFolder, *, method: str, seed: int, fingerprint: str,
          progress: Callable[[dict], None] | None = None,
          timings: dict[int, float] | None = None) -> tuple[list[dict], int | None]:
    """Run iterations 0 … ``iterations`` writing a checkpoint and ``history.tsv`` into the run folder after each.

    If ``run`` already has checkpoints, the run continues from the last one (its history rows
    after it are dropped) and ends with the same results as an uninterrupted run. A trainer that is
    ``stopped`` (early stopping) ends the run before ``iterations``. Checkpoints
    of a different configuration (``fingerprint``: everything that determines the results
    except the number of iterations, so raising it extends a run) are deleted with a warning
    and the run starts afresh. ``progress(row)`` is called
    after every iteration (also for the rows restored on resume). Returns the rows of
    iterations 0 … max(iterations, last) and the iteration resumed from (None: fresh run).
    ``timings`` (when given) receives the wall time of every iteration run by this call, s: rows
    and checkpoints hold no timings, so identical runs (and a resumed run) write identical bytes.
    """
    out = run.path
    found = run.checkpoints()
    rows: list[dict] = []
    resumed_from = None
    if found:
        for path in found.values():      # every one, not only the last: select and evaluate read them
            verify_checkpoint(path)
        try:
            ck = load_checkpoint(found[max(found)])
            stale = None
            if ck.get("fingerprint") != fingerprint or ck.get("method") != method or ck.get("seed") != seed:
                stale = f"a different run configuration (method {ck.get('method')}, seed {ck.get('seed')})"
        except CheckpointFormatError:
            stale = f"an older checkpoint format (this code writes format {FORMAT})"
        if stale is not None:
            # Stale checkpoints of another configuration or format (dvc.yaml persists the checkpoints folder
            # across parameter and code changes): they cannot be continued, so the run starts afresh.
            warnings.warn(f"{out}: checkpoints of {stale} are discarded; training starts from iteration 0",
                          stacklevel=2)
            for path in found.values():
                path.unlink()
            found = {}
    if found:
        resumed_from = max(found)
        trainer.load_state_dict(ck)
        old = run.read_history() if run.history_path.exists() else []
        rows = [r for r in old if r["iteration"] <= resumed_from]
        if [r["iteration"] for r in rows] != list(range(resumed_from + 1)):
            # History lost or out of step with the checkpoints: every checkpoint carries its row.
            missing = [k for k in range(resumed_from + 1) if k not in found]
            if missing:
                raise InputError(f"{out}: history.tsv is incomplete and checkpoint(s) {missing} are missing")
            rows = [load_checkpoint(found[k])["row"] for k in range(resumed_from + 1)]
        run.write_history(rows)
        if progress is not None:
            for r in rows:
                progress(r)
    while trainer.iteration < iterations and not trainer.stopped:
        start = time.perf_counter()
        row = trainer.run_iteration()
        if timings is not None:
            timings[row["iteration"]] = time.perf_counter() - start
        checkpoint = {
            "format": FORMAT, "method": method, "seed": seed, "feature_set": trainer.features.name,
            "dims": trainer.dims, "hidden": trainer.hidden, "fingerprint": fingerprint, "row": row,
            **trainer.state_dict(),
        }
        save_checkpoint(run.checkpoint(row["iteration"]), checkpoint)
        rows.append(row)
        run.write_history(rows)
        if progress is not None:
            progress(row)
    return rows, resumed_from
