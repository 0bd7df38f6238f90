"""EpisodeTrace: everything that happened in one evaluated episode, for metrics and recordings.

Produced by the evaluation rollouts (``socialnav.eval``), consumed by the metrics and by the
Rerun recordings (``socialnav.viz``). Arrays are per step: index 0 is the reset state, index
t the state after t actions, so the state arrays have ``n_steps + 1`` rows and the per-action
arrays ``n_steps``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from socialnav.env.replay import Reason
from socialnav.features.core import N_RISK_BINS

# dtype kinds (numpy ``dtype.kind``) by name, for the messages.
_KINDS = {"iu": "integer", "f": "float", "b": "bool"}


@dataclass(frozen=True)
class EpisodeTrace:
    """One episode. Positions m, headings rad, speeds m/s, frames are the scene's local frames."""

    method: str
    seed: int
    dataset: str
    scene: str
    ped_id: int
    col: int                    # scene column of the replaced pedestrian
    frames: np.ndarray          # [n + 1] int64 local scene frame of each state
    pos: np.ndarray             # [n + 1, 2] float64 agent position
    heading: np.ndarray         # [n + 1] float64
    speed: np.ndarray           # [n + 1] float64
    goal: np.ndarray            # [2] float64
    actions: np.ndarray         # [n] int64 chosen action (-1 where the controller is not action-based)
    in_contact: np.ndarray      # [n + 1] bool overlapping a pedestrian
    min_ped_dist: np.ndarray    # [n + 1] float64 distance to the nearest pedestrian (inf if none on screen)
    reason: int                 # socialnav.env.replay.Reason of the end
    horizon: int                # H_p
    risk_levels: np.ndarray | None = None   # [n + 1, 16] int8 risk level per bin (0 high, 1 medium, 2 low)
    reward: np.ndarray | None = None        # [n + 1] float32 learned reward of each state (IRL methods)
    extras: dict = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        return int(self.actions.shape[0])

    def __post_init__(self) -> None:
        _check_array("actions", self.actions, None, "iu")
        if self.actions.ndim != 1:
            raise ValueError(f"EpisodeTrace.actions: expected shape (n,), got {self.actions.shape}")
        n1 = self.actions.shape[0] + 1
        _check_array("frames", self.frames, (n1,), "iu")
        _check_array("pos", self.pos, (n1, 2), "f")
        _check_array("heading", self.heading, (n1,), "f")
        _check_array("speed", self.speed, (n1,), "f")
        _check_array("goal", self.goal, (2,), "f")
        _check_array("in_contact", self.in_contact, (n1,), "b")
        _check_array("min_ped_dist", self.min_ped_dist, (n1,), "f")
        if self.risk_levels is not None:
            _check_array("risk_levels", self.risk_levels, (n1, N_RISK_BINS), "iu")
        if self.reward is not None:
            _check_array("reward", self.reward, (n1,), "f")
        if self.reason not in {int(r) for r in Reason}:
            known = ", ".join(f"{int(r)} {r.name}" for r in Reason)
            raise ValueError(f"EpisodeTrace.reason: expected a Reason ({known}), got {self.reason!r}")
        if not self.horizon >= 1:
            raise ValueError(f"EpisodeTrace.horizon: expected H_p >= 1 step, got {self.horizon!r}")


def _check_array(name: str, value: object, shape: tuple[int, ...] | None, kinds: str) -> None:
    """ValueError naming ``EpisodeTrace.<name>`` unless ``value`` is an array of ``shape`` (None: any) and of a
    dtype kind in ``kinds``."""
    if not isinstance(value, np.ndarray):
        raise ValueError(f"EpisodeTrace.{name}: expected a numpy array, got {type(value).__name__}")
    if shape is not None and value.shape != shape:
        raise ValueError(f"EpisodeTrace.{name}: expected shape {shape}, got {value.shape}")
    if value.dtype.kind not in kinds:
        raise ValueError(f"EpisodeTrace.{name}: expected {_KINDS[kinds]} values, got dtype {value.dtype}")


def flat_states(traces: list[EpisodeTrace]) -> tuple[np.ndarray, np.ndarray]:
    """Episode index per state ``[N]`` and, per state, whether it continues the previous one (same episode)."""
    lengths = np.array([tr.n_steps + 1 for tr in traces], np.int64)
    ep = np.repeat(np.arange(len(traces)), lengths)
    cont = np.zeros(ep.size, bool)
    cont[1:] = ep[1:] == ep[:-1]
    return ep, cont
