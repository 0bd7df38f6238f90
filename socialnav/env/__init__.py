"""Batched lock-step replay environment and the 35-action table."""

from socialnav.env.actions import KEEP, N_ACTIONS, ActionTable
from socialnav.env.replay import (
    EnvParams,
    EnvState,
    Observation,
    Reason,
    action_for_motion,
    decision_horizons,
    horizons,
    neighbours,
    reset,
    step,
    step_decision,
    step_ground_truth,
    step_ground_truth_decision,
    wrap_angle,
)

__all__ = [
    "KEEP", "N_ACTIONS", "ActionTable", "EnvParams", "EnvState", "Observation", "Reason", "action_for_motion",
    "decision_horizons", "horizons", "neighbours", "reset", "step", "step_decision", "step_ground_truth",
    "step_ground_truth_decision", "wrap_angle",
]
