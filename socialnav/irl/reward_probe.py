"""What a learned reward says about the states the humans were in: R on the demonstrations, grouped by risk.

The evaluation's reward table (``reward_high_risk`` / ``reward_low_risk``) averages R over the states each policy
visited, so its contrast mixes what the reward says with where the policy went: a policy that avoids risk visits
few risky states, and different methods are compared on different states. This probe reads every learned reward
on the same states: the demonstrations of an evaluation dataset (its pedestrians' ground-truth episodes, those
the evaluation replaces: ``eval.max_peds``), their non-terminal rows, grouped by what the ``risk_ttc`` features
of those very rows say:

- ``ttc_soon``: some sector (of 4) holds a pedestrian on course to contact within 1 s (the ttc block's first bin);
- ``ttc_clear``: no sector holds a course to contact within 4 s (every sector in the block's last bin);
- ``risk_high``: at least one φ_R bin at high risk (the evaluation's definition of a high-risk state);
- ``risk_free``: no φ_R bin at high risk.

Per seed, the mean R of each group and R's standard deviation over all the rows (its scale, which differs between
methods and seeds: a contrast divided by it compares them). A reward that teaches avoidance is lower in
``ttc_soon`` than in ``ttc_clear``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from socialnav.demos.svf import StateTrajectories
from socialnav.features.core import N_RISK_BINS, RISK_LEVELS, FeatureSet

GROUP_SET = "risk_ttc"          # the feature set whose blocks define the groups
GROUPS = ("ttc_soon", "ttc_clear", "risk_high", "risk_free")   # the report's contrasts: soon − clear, high − free
TTC_SECTORS, TTC_BINS = 4, 4


def risk_groups(states: np.ndarray, fs: FeatureSet) -> dict[str, np.ndarray]:
    """``{group: bool [N]}`` over state vectors ``[N, F + 2]`` of feature set ``fs`` (``risk_ttc``: it has a ``ttc``
    and a ``risk`` block); a terminal row (an ``at_goal`` or ``collided`` bit set) is in no group. ValueError for a
    feature set without those blocks or states of another width."""
    ttc_cols, risk_cols = fs.block_slice("ttc"), fs.block_slice("risk")
    if ttc_cols is None or risk_cols is None:
        raise ValueError(f"feature set {fs.name} has no ttc and risk blocks (the groups are {GROUP_SET}'s)")
    if states.ndim != 2 or states.shape[1] != fs.dim + 2:
        raise ValueError(f"states of shape {states.shape}; expected [N, {fs.dim + 2}] ({fs.name} + 2 terminal bits)")
    live = ~states[:, fs.dim:].any(axis=1)
    ttc = states[:, ttc_cols].reshape(-1, TTC_SECTORS, TTC_BINS).astype(bool)
    level = states[:, risk_cols].reshape(-1, N_RISK_BINS, len(RISK_LEVELS)).argmax(axis=2)
    high = (level == RISK_LEVELS.index("high")).any(axis=1)
    return {"ttc_soon": live & ttc[:, :, 0].any(axis=1), "ttc_clear": live & ttc[:, :, -1].all(axis=1),
            "risk_high": live & high, "risk_free": live & ~high}


def aligned(own: StateTrajectories, groups: StateTrajectories) -> bool:
    """Whether two feature sets' demonstrations of one scene hold the same rows (episodes, steps) in one order."""
    return np.array_equal(own.offsets, groups.offsets) and np.array_equal(own.t, groups.t)


def group_means(rewards: np.ndarray, masks: dict[str, np.ndarray]) -> dict[str, float | None]:
    """Mean of ``rewards [N]`` in each group (None for an empty one) and ``std``, their standard deviation over the
    rows of any group (population, ddof 0)."""
    live = np.logical_or.reduce(list(masks.values()))
    out: dict[str, float | None] = {g: (float(rewards[m].mean()) if m.any() else None) for g, m in masks.items()}
    out["std"] = float(rewards[live].std()) if live.any() else None
    return out


def probe(reward: Callable[[np.ndarray], np.ndarray], states: np.ndarray,
          masks: dict[str, np.ndarray]) -> dict[str, float | None]:
    """:func:`group_means` of ``reward`` (state vectors ``[N, F + 2]`` → ``[N]``) on the rows of ``states``."""
    live = np.logical_or.reduce(list(masks.values()))
    values = np.full(states.shape[0], np.nan)
    values[live] = np.asarray(reward(states[live]), dtype=np.float64)
    return group_means(values, masks)

