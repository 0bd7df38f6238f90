"""The history columns every trainer writes (``socialnav.artifacts.HISTORY_COLUMNS``) and the greedy rollout they
are measured on."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from socialnav.data.scene import Scene
from socialnav.demos.expert import ExpertData
from socialnav.demos.svf import StateTrajectories, align, collect_states, svf_difference
from socialnav.env.replay import EnvParams, Reason
from socialnav.features.core import FeatureSet
from socialnav.rl.a2c import greedy_actor
from socialnav.rl.networks import PolicyNet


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
