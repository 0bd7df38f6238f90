"""The 35-action table (docs/method.md §2).

Action a = 7·i_v + i_h: ``a % 7`` is the heading-change index, ``a // 7`` the speed-change
index. The action that keeps course and speed is :attr:`ActionTable.keep` (17 with the default
tables: i_v = 2, i_h = 3); every caller asks the table for it, so a table whose zero changes sit
elsewhere keeps course too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_HEADINGS = 7
N_SPEEDS = 5
N_ACTIONS = N_HEADINGS * N_SPEEDS


@dataclass(frozen=True, eq=False)
class ActionTable:
    """Per-action heading change ``dh`` (rad) and speed change ``dv`` (m/s), each ``[35]`` float64."""

    dh: np.ndarray
    dv: np.ndarray

    @classmethod
    def from_deltas(cls, heading_deltas_deg: list[float], speed_deltas: list[float]) -> ActionTable:
        h = np.deg2rad(np.asarray(heading_deltas_deg, np.float64))
        v = np.asarray(speed_deltas, np.float64)
        if h.shape != (N_HEADINGS,) or v.shape != (N_SPEEDS,):
            raise ValueError(f"expected {N_HEADINGS} heading and {N_SPEEDS} speed changes, got {h.size} and {v.size}")
        # Keep course (the hold between decisions, the keep_course baseline) needs both zero changes.
        for what, deltas in (("heading_deltas_deg", heading_deltas_deg), ("speed_deltas", speed_deltas)):
            if 0.0 not in list(deltas):
                raise ValueError(f"{what}: expected a zero change among {list(deltas)} (the keep-course action)")
        a = np.arange(N_ACTIONS)
        return cls(dh=h[a % N_HEADINGS], dv=v[a // N_HEADINGS])

    def index(self, heading_idx: int, speed_idx: int) -> int:
        return N_HEADINGS * speed_idx + heading_idx

    @property
    def keep(self) -> int:
        """The action that changes neither heading nor speed."""
        return int(np.argmax((self.dh == 0) & (self.dv == 0)))
