"""State rows: the terminal bits a state carries, and exact counting of distinct rows (byte for byte)."""

from __future__ import annotations

import numpy as np

from socialnav.env import kernels
from socialnav.env.replay import Observation


def with_terminal_bits(phi: np.ndarray, obs: Observation, keep_features: bool = False) -> np.ndarray:
    """State vectors ``[B, dim + 2]``: features then the ``at_goal`` / ``collided`` bits.

    A terminal state is absorbing. With ``keep_features`` (``features.terminal_features: last``)
    it is the features of the state where the episode ended plus its bit; otherwise it is
    canonical: all features zero, one bit set, so the goal state and the collision state are
    each one state in the SVF. Why ``last`` is the default (docs/ablations.md): with zeroed
    terminal features every non-terminal state shares ~19 always-on input bits that no
    terminal state has, so those bits act as an "alive" indicator whose reward MEDIRL raises
    ~19x faster than the goal bit's whenever the agent collides more than the expert.
    """
    terminal = (obs.at_goal | obs.collided)[:, None]
    body = (phi if keep_features else np.where(terminal, 0, phi)).astype(np.uint8)
    return np.concatenate([body, obs.at_goal[:, None].astype(np.uint8), obs.collided[:, None].astype(np.uint8)],
                          axis=1)


def row_view(x: np.ndarray) -> np.ndarray:
    """``[N]`` one opaque item per row of a 2-D array (numpy's ``void`` of the row's bytes): rows compare and sort as
    byte strings, so one 1-D ``np.unique`` or ``searchsorted`` handles whole state vectors."""
    x = np.ascontiguousarray(x)
    return x.view(np.dtype((np.void, x.dtype.itemsize * x.shape[1]))).ravel()


def unique_rows(x: np.ndarray, weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Distinct rows of a 2-D uint8 array (sorted) and their summed weights (counts if None)."""
    if x.ndim != 2:
        raise ValueError(f"expected a 2-D array of state vectors, got shape {x.shape}")
    if x.shape[0] == 0:
        return x.copy(), np.zeros(0)
    _, first, inverse = np.unique(row_view(x), return_index=True, return_inverse=True)
    w = np.ones(x.shape[0]) if weights is None else np.asarray(weights, np.float64)
    sums = np.bincount(inverse.ravel(), weights=w, minlength=first.size)
    return x[first], sums


def unique_index(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct rows of a 2-D uint8 array (sorted, as :func:`unique_rows`) and the index of each row of ``x``
    among them (``[N]`` int64): ``x == unique[index]``."""
    u, _ = unique_rows(x)
    return u, np.searchsorted(row_view(u), row_view(x))


class RowTable:
    """The distinct rows of the uint8 state vectors added to it, ``[count, dim]`` in order of first occurrence, with
    each added row's index among them: what lets a network run once per distinct state and its outputs be kept
    for the states met again (a compiled hash table, :func:`socialnav.env.kernels.table_add`).

    A batch of a few hundred episodes holds about half as many distinct feature vectors, and an A2C rollout's 16
    decisions about a quarter (many states repeat: no one near, the goal ahead).
    """

    def __init__(self, dim: int, capacity: int = 1024) -> None:
        self.dim = int(dim)
        self.count = 0
        self._alloc(max(int(capacity), 1))

    def _alloc(self, capacity: int) -> None:
        self.rows = np.zeros((capacity, self.dim), np.uint8)
        size = 1
        while size < 2 * capacity:
            size *= 2
        self.table = np.full(size, -1, np.int64)

    @property
    def capacity(self) -> int:
        return int(self.rows.shape[0])

    @property
    def distinct(self) -> np.ndarray:
        """``[count, dim]`` the distinct rows so far (a view: copy it to keep it past :meth:`clear`)."""
        return self.rows[:self.count]

    def clear(self) -> None:
        self.count = 0
        self.table.fill(-1)

    def add(self, x: np.ndarray) -> np.ndarray:
        """Add the rows of ``x [N, dim]`` (uint8); return each one's index into :attr:`distinct` (``[N]`` int64).
        Rows not seen before are appended: ``distinct[old_count:]`` are the new ones."""
        if x.ndim != 2 or x.shape[1] != self.dim:
            raise ValueError(f"expected state vectors [N, {self.dim}], got shape {x.shape}")
        if self.count + x.shape[0] > self.capacity:     # grow, and re-add the rows kept: they keep their indices
            kept = self.rows[:self.count].copy()
            self._alloc(2 * (self.count + x.shape[0]))
            _, self.count = kernels.table_add(kept, self.rows, self.table, 0)
        index, self.count = kernels.table_add(x, self.rows, self.table, self.count)
        return index


def distinct_index(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct rows of a 2-D uint8 array, in order of first occurrence, and the index of each row of ``x`` among
    them (``[N]`` int64): ``x == distinct[index]`` (one :class:`RowTable`)."""
    if x.ndim != 2:
        raise ValueError(f"expected a 2-D array of state vectors, got shape {x.shape}")
    table = RowTable(x.shape[1], x.shape[0])
    index = table.add(x)
    return table.distinct.copy(), index
