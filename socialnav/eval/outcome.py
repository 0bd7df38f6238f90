"""The outcome of an evaluated episode: one vocabulary for the episodes table, the recordings index and
the report.

Exhaustive and exclusive:
- ``success``: reached the goal without ever touching a pedestrian;
- ``goal_after_collision``: reached the goal, with at least one contact on the way;
- ``collision``: did not reach the goal within H_p and touched someone;
- ``timeout``: did not reach the goal within H_p and touched nobody.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

OUTCOMES = ("success", "goal_after_collision", "collision", "timeout")


def outcome(goal_reached: npt.ArrayLike, collided: npt.ArrayLike) -> np.ndarray:
    """The outcome word of each episode (``[N]`` str) from whether it reached its goal and ever touched a
    pedestrian (both ``[N]`` bool; a scalar pair gives a 0-d array)."""
    goal_reached = np.asarray(goal_reached, bool)
    collided = np.asarray(collided, bool)
    return np.where(goal_reached, np.where(collided, OUTCOMES[1], OUTCOMES[0]),
                    np.where(collided, OUTCOMES[2], OUTCOMES[3]))
