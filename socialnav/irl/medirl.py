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

import time
import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import torch

from socialnav.artifacts import RunFolder
from socialnav.config import IrlConfig, RlConfig
from socialnav.data.scene import Scene
from socialnav.env.replay import EnvParams, Reason
from socialnav.errors import InputError
from socialnav.features.core import FeatureSet
from socialnav.irl.expert import ExpertData
from socialnav.irl.svf import StateTrajectories, align, collect_states, svf_difference
from socialnav.rl.a2c import greedy_actor
from socialnav.rl.checkpoint import FORMAT, load_checkpoint, save_checkpoint, verify_checkpoint
from socialnav.rl.networks import PolicyNet, RewardNet
from socialnav.rl.rewards import handcrafted_reward, handcrafted_state_reward, learned_reward
from socialnav.rl.solver import load_rng_state, make_solver, rng_state

if TYPE_CHECKING:  # pragma: no cover - socialnav.runs imports this module
    from socialnav.runs import Trainer


def reward_loss(reward_net: RewardNet, states: torch.Tensor, mu_agent: torch.Tensor,
                mu_expert: torch.Tensor) -> torch.Tensor:
    """Σ_s R_θ(s)·(μ_π(s) − μ_D(s)) over aligned states ``[U, F + 2]`` (its θ-gradient is Eq. 3)."""
    return (reward_net(states) * (mu_agent - mu_expert)).sum()


def return_per_episode(trajectories: StateTrajectories, state_reward: Callable[[np.ndarray], np.ndarray]) -> float:
    """Mean over episodes of Σ_t R(s_t) over the H_p counted steps (absorbing padding included, undiscounted)."""
    r = state_reward(trajectories.states).astype(np.float64)
    return float((trajectories.weights * r).sum() / trajectories.horizon.size)


class Medirl:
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
                 device: str | torch.device = "cpu") -> None:
        if expert.feature_set != features.name or expert.dim != features.dim:
            raise InputError(f"expert features are {expert.feature_set} (dim {expert.dim}), but training uses "
                             f"{features.name} (dim {features.dim})")
        self.scene, self.expert, self.params, self.features = scene, expert, params, features
        self.irl, self.rl, self.rng, self.generator = irl, rl, rng, generator
        self.device = torch.device(device)
        self.cols = np.asarray(expert.cols, np.int64)
        dim = features.dim
        self.policy = PolicyNet(dim, rl.hidden, generator=generator).to(self.device)
        self.reward_net: RewardNet | None = None
        self.reward_optimizer: torch.optim.Optimizer | None = None
        if learn_reward:
            self.reward_net = RewardNet(dim + 2, irl.reward_hidden, generator=generator,
                                        output=irl.reward_output).to(self.device)
            opt = torch.optim.Adam if irl.reward_optimizer == "adam" else torch.optim.SGD
            self.reward_optimizer = opt(self.reward_net.parameters(), lr=irl.reward_lr)
            reward_fn = learned_reward(self.reward_net, self.device)
            self.state_reward = lambda v: reward_fn(v, None)
        else:
            reward_fn = handcrafted_reward(rl)
            self.state_reward = handcrafted_state_reward(rl)
        # The policy solver (rl.solver): A2C or SB3 PPO, one interface (socialnav.rl.solver.PolicySolver).
        self.solver = make_solver(scene, self.cols, params, features, self.policy, rl, reward_fn, rng,
                                  device=self.device)
        self.iteration = -1  # the last completed iteration

    @property
    def dims(self) -> dict:
        return {"features": self.features.dim, "state": self.features.dim + 2}

    @property
    def stopped(self) -> bool:
        """MEDIRL runs all its iterations."""
        return False

    @property
    def hidden(self) -> dict:
        learned = self.reward_net is not None
        return {"policy": self.rl.hidden, "reward": self.irl.reward_hidden if learned else None,
                "reward_output": self.irl.reward_output if learned else None}

    def agent_trajectories(self) -> StateTrajectories:
        """The greedy lock-step rollout of the current policy from every training pedestrian (Eq. 5)."""
        act = greedy_actor(self.policy, self.device)
        return collect_states(self.scene, self.cols, self.params, self.features, act=act)

    def reward_update(self, states: np.ndarray, mu_pi: np.ndarray, mu_d: np.ndarray) -> None:
        """``irl.reward_steps`` steps of the reward optimiser on :func:`reward_loss` (+ ``irl.reward_l2`` · ‖W‖²).

        ``states [U, F + 2]``, ``mu_pi [U]``, ``mu_d [U]``: this iteration's agent SVF and the expert's
        on the union of their states, ``align(agent_svf, expert.svf)``.
        """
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
        tr = self.agent_trajectories()
        states, mu_pi, mu_d = align(tr.svf(), self.expert.svf)      # once per iteration: the row and the update
        row = {
            "iteration": k,
            "svf_diff": svf_difference(mu_d, mu_pi),
            "mean_return": return_per_episode(tr, self.state_reward),
            "goal_rate": float(np.mean(tr.reason == Reason.GOAL)),
            "collision_rate": float(np.mean(tr.reason == Reason.COLLISION)),
            "timeout_rate": float(np.mean(tr.reason == Reason.TIMEOUT)),
            "solver_policy_loss": losses[0], "solver_value_loss": losses[1], "solver_entropy": losses[2],
        }
        checked = {"mean return": row["mean_return"], "SVF difference": row["svf_diff"]}
        if k > 0 and self.irl.rl_updates_per_iter > 0:   # no update: NaN losses by design
            checked |= {"policy loss": losses[0], "value loss": losses[1], "entropy": losses[2]}
        check_finite(k, checked, self.policy, "policy", "rl.lr")
        if k > 0 and self.reward_net is not None:
            self.reward_update(states, mu_pi, mu_d)
            check_finite(k, {}, self.reward_net, "reward net", "irl.reward_lr")
        self.iteration = k
        return row

    # ------------------------------------------------------------------ checkpoint
    def state_dict(self) -> dict:
        solver = self.solver.state_dict()   # stored under "a2c" (the checkpoint format predates PPO)
        return {
            "iteration": self.iteration,
            "policy": self.policy.state_dict(),
            "reward": None if self.reward_net is None else self.reward_net.state_dict(),
            "policy_optimizer": solver.pop("optimizer"),
            "reward_optimizer": None if self.reward_optimizer is None else self.reward_optimizer.state_dict(),
            "a2c": solver,
            "rng": rng_state(self.rng, self.generator),
        }

    def load_state_dict(self, sd: dict) -> None:
        if (sd["reward"] is None) != (self.reward_net is None):
            raise InputError("checkpoint and run disagree on whether the reward is learned")
        self.policy.load_state_dict(sd["policy"])
        if self.reward_net is not None:
            self.reward_net.load_state_dict(sd["reward"])
            self.reward_optimizer.load_state_dict(sd["reward_optimizer"])
        self.solver.load_state_dict({"optimizer": sd["policy_optimizer"], **sd["a2c"]})
        load_rng_state(self.rng, self.generator, sd["rng"])
        self.iteration = int(sd["iteration"])


class Diverged(InputError):
    """Training produced a non-finite loss, return or weight (too large a learning rate, usually)."""


def check_finite(iteration: int, values: dict[str, float], net: torch.nn.Module, what: str, lr_key: str) -> None:
    """Raise :class:`Diverged` naming the first non-finite value or parameter of ``net``."""
    bad = [name for name, v in values.items() if not np.isfinite(v)]
    bad += [f"{what} weight {name}" for name, p in net.named_parameters() if not torch.isfinite(p).all()]
    if bad:
        raise Diverged(f"iteration {iteration}: {bad[0]} is not finite; training stopped before writing this "
                       f"iteration's checkpoint (lower {lr_key}?)")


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
        ck = load_checkpoint(found[max(found)])
        if ck.get("fingerprint") != fingerprint or ck.get("method") != method or ck.get("seed") != seed:
            # Stale checkpoints of another configuration (dvc.yaml persists the checkpoints folder across
            # parameter changes): they cannot be continued, so the run starts afresh.
            warnings.warn(f"{out}: checkpoints of a different run configuration (method {ck.get('method')}, "
                          f"seed {ck.get('seed')}) are discarded; training starts from iteration 0", stacklevel=2)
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
