"""State visitation frequencies over exact discrete feature vectors (docs/method.md §4, Eq. 5).

A state is its feature vector with two terminal bits appended (``at_goal``, ``collided``):
``[F + 2]`` uint8. For pedestrian p a trajectory is counted for exactly H_p steps; one that
ends earlier (at the goal, or by a collision) is padded to H_p with its absorbing terminal
state. Expert and agent SVFs are both normalised by the same total Σ_p H_p, so they are
comparable and each sums to 1.

Everything is batched: rollouts run all pedestrians in lock-step and counting is one
``np.unique`` over rows.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from socialnav.data.scene import Scene
from socialnav.env.replay import (
    EnvParams,
    Observation,
    Reason,
    action_for_motion,
    check_actions,
    decision_horizons,
    decisions_taken,
    reset,
    step_decision,
    step_ground_truth_decision,
    take,
)
from socialnav.features.core import FeatureSet, row_view, unique_index, unique_rows

__all__ = ["unique_index", "unique_rows"]   # re-exported: the SVF's own callers import them from here


@dataclass(frozen=True)
class SVF:
    """``states [S, D]`` uint8 (distinct, sorted) with visitation ``mass [S]`` summing to 1."""

    states: np.ndarray
    mass: np.ndarray

    def __post_init__(self) -> None:
        if self.states.ndim != 2 or self.mass.shape != (self.states.shape[0],):
            raise ValueError(f"SVF: states [S, D] and mass [S] expected, got {self.states.shape}, {self.mass.shape}")

    @classmethod
    def from_counts(cls, states: np.ndarray, weights: np.ndarray, total: float) -> SVF:
        u, w = unique_rows(states, weights)
        return cls(states=u, mass=w / float(total))

    @property
    def dim(self) -> int:
        return self.states.shape[1]


def align(a: SVF, b: SVF) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Union of visited states and both SVFs on it: ``(states [U, D], mu_a [U], mu_b [U])``."""
    if a.dim != b.dim:
        raise ValueError(f"SVFs over different state spaces: dim {a.dim} vs {b.dim}")
    both = np.concatenate([a.states, b.states])
    u, _ = unique_rows(both)
    idx = np.searchsorted(row_view(u), row_view(both))
    mu_a = np.bincount(idx[: len(a.states)], weights=a.mass, minlength=len(u))
    mu_b = np.bincount(idx[len(a.states):], weights=b.mass, minlength=len(u))
    return u, mu_a, mu_b


def svf_difference(mu_expert: np.ndarray, mu_agent: np.ndarray) -> float:
    """The paper's "SVF difference" ‖μ_D − μ_π‖₁ of two SVFs on the union of their visited states.

    ``mu_expert``, ``mu_agent`` ``[U]``: the masses :func:`align` puts on one state list, so one
    alignment serves both this and the reward update (``_, mu_d, mu_pi = align(expert, agent)``).
    """
    if mu_expert.shape != mu_agent.shape or mu_expert.ndim != 1:
        raise ValueError(f"svf_difference: expected two aligned [U] masses, got {mu_expert.shape} and "
                         f"{mu_agent.shape}")
    return float(np.abs(mu_expert - mu_agent).sum())


@dataclass(frozen=True)
class StateTrajectories:
    """Counted states of B episodes, flattened in episode order.

    ``states [N, D]`` uint8 (features + terminal bits), ``weights [N]`` (1 for a visited
    state, H_p − t for an absorbing terminal state reached at step t), ``episode [N]``,
    ``t [N]`` decision index, ``offsets [B + 1]`` (episode b's rows are offsets[b]:offsets[b+1]),
    ``horizon [B]`` counted decisions D_p = ceil(H_p / k) (H_p itself when every frame is a
    decision), ``reason [B]`` why each episode ended, ``steps [B]`` frames taken.

    ``actions [N]`` int64 (optional, :func:`collect_states` fills it): the action taken at each counted
    decision, −1 where none was (a terminal state, or the last counted decision). For a replayed
    demonstration it is the expert's action, :func:`~socialnav.env.replay.action_for_motion` of the
    state at the decision and the expert's heading and speed at the next one (docs/method.md §5's
    adapter); row i + 1 is then the state that the step from row i reached (same episode).
    """

    states: np.ndarray
    weights: np.ndarray
    episode: np.ndarray
    t: np.ndarray
    offsets: np.ndarray
    horizon: np.ndarray
    reason: np.ndarray
    steps: np.ndarray
    actions: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.states, np.ndarray) and self.states.ndim == 2 and self.states.dtype == np.uint8):
            raise ValueError(f"StateTrajectories.states: expected a uint8 array [N, D], got "
                             f"{getattr(self.states, 'shape', type(self.states).__name__)} "
                             f"{getattr(self.states, 'dtype', '')}")
        N = self.states.shape[0]
        B = self.horizon.shape[0] if isinstance(self.horizon, np.ndarray) else -1
        for name, shape, kinds in (("weights", (N,), "fiu"), ("episode", (N,), "iu"), ("t", (N,), "iu"),
                                   ("horizon", (B,), "iu"), ("offsets", (B + 1,), "iu"), ("reason", (B,), "iu"),
                                   ("steps", (B,), "iu")):
            value = getattr(self, name)
            if not isinstance(value, np.ndarray) or value.shape != shape or value.dtype.kind not in kinds:
                what = "numeric" if "f" in kinds else "integer"
                got = f"{value.shape} {value.dtype}" if isinstance(value, np.ndarray) else type(value).__name__
                raise ValueError(f"StateTrajectories.{name}: expected {what} shape {shape} "
                                 f"(N = {N} states, B = {B} episodes), got {got}")
        if self.actions is not None and (not isinstance(self.actions, np.ndarray) or self.actions.shape != (N,)
                                         or self.actions.dtype.kind not in "iu"):
            got = (f"{self.actions.shape} {self.actions.dtype}" if isinstance(self.actions, np.ndarray)
                   else type(self.actions).__name__)
            raise ValueError(f"StateTrajectories.actions: expected integer shape ({N},), got {got}")
        if self.offsets[0] != 0 or self.offsets[-1] != N or (np.diff(self.offsets) < 0).any():
            raise ValueError(f"StateTrajectories.offsets: expected non-decreasing from 0 to N = {N}, "
                             f"got {self.offsets[:3].tolist()}...{self.offsets[-1:].tolist()}")
        if not np.array_equal(self.episode, np.repeat(np.arange(B), np.diff(self.offsets))):
            raise ValueError("StateTrajectories.episode: expected episode b on rows offsets[b]:offsets[b + 1]")

    def svf(self) -> SVF:
        """The SVF of these trajectories, normalised by their total weight: Σ D_p when decisions are the
        instants of a fixed schedule, more when ``env.decide_on`` adds event decisions."""
        return SVF.from_counts(self.states, self.weights, float(self.weights.sum()))


ActFn = Callable[[Observation, np.ndarray], np.ndarray]
"""A controller for rollouts: ``act(obs, phi) -> actions [B]`` (phi = the features of obs, uint8)."""


def collect_states(scene: Scene, cols: np.ndarray, params: EnvParams, features: FeatureSet,
                   act: ActFn | None = None, terminate_on_collision: bool | None = None) -> StateTrajectories:
    """Roll out one episode per column in lock-step and record every counted state.

    ``act`` None replays the ground truth (demonstrations); otherwise it is called once per
    decision with the observation and its features. The state at every decision is counted while
    decisions are counted: decision instants d = 0 … D_p − 1 of k = ``params.control_every``
    frames (D_p = ceil(H_p / k)), i.e. a decision at frame t counts while ceil(t / k) < D_p (with
    ``env.decide_on`` events a decision can fall between those instants, and counts the same way).
    The first terminal state carries the weight of the decision instants left, D_p − ceil(t / k)
    (absorbing padding). Counted per decision instant, so without events each episode's weights
    sum to D_p. ``actions`` holds the action of every counted decision that was stepped (−1 otherwise;
    for the demonstrations the expert's action, see :class:`StateTrajectories`).
    """
    k = params.control_every
    state, obs = reset(scene, cols, params)
    B = state.batch
    H = decision_horizons(state.horizon, k)
    frames_h = state.horizon
    last_counted = (H - 1) * k             # frame of the last counted decision instant
    alive = np.arange(B)                   # original episode index of each row of the (compacted) batch
    final_reason = np.zeros(B, np.int8)
    final_steps = np.zeros(B, np.int64)
    chunks_s, chunks_w, chunks_e, chunks_t = [], [], [], []
    stepped_e, stepped_d, stepped_a = [], [], []
    d = 0
    while True:
        phi = features(obs)
        vec = features.states(phi, obs)
        h = H[alive]
        terminal = obs.done & (obs.at_goal | obs.collided)
        taken = decisions_taken(state.t, k)
        # A terminal state reached after the last counted instant weighs 0: it is not a counted state.
        counted = (taken < h) | terminal
        chunks_s.append(vec[counted])
        chunks_w.append(np.where(terminal, np.maximum(h - taken, 0), 1)[counted])
        chunks_e.append(alive[counted])
        chunks_t.append(np.full(int(counted.sum()), d))
        # An episode leaves the batch once its terminal state is counted or no later decision can be counted.
        finished = obs.done | (state.t >= last_counted[alive])
        if finished.any():
            ended = obs.done & (taken < h)           # ended where it still counts; else: at the horizon
            final_reason[alive[finished]] = np.where(ended, state.reason, Reason.TIMEOUT)[finished]
            final_steps[alive[finished]] = np.where(ended, state.t, frames_h[alive])[finished]
            keep = np.flatnonzero(~finished)
            if keep.size == 0:
                break
            state, obs = take(scene, state, keep)
            alive, phi = alive[keep], phi[keep]
        if act is None:
            before = state
            state, obs = step_ground_truth_decision(scene, state, params, features.events)
            actions = action_for_motion(before, state.heading, state.speed, params)
        else:
            actions = check_actions(act(obs, phi), state.batch).astype(np.int64)
            state, obs = step_decision(scene, state, actions, params, terminate_on_collision, features.events)
        # Every stepped episode was counted at this decision (it is alive, so its decision is counted).
        stepped_e.append(alive)
        stepped_d.append(np.full(alive.size, d))
        stepped_a.append(actions)
        d += 1
    states = np.concatenate(chunks_s)
    weights = np.concatenate(chunks_w).astype(np.float64)
    episode = np.concatenate(chunks_e)
    t_idx = np.concatenate(chunks_t)
    order = np.lexsort((t_idx, episode))
    episode = episode[order]
    offsets = np.searchsorted(episode, np.arange(B + 1))
    # Episode e's rows are its decisions 0, 1, … in order, so decision d of e is row offsets[e] + d.
    actions = np.full(states.shape[0], -1, np.int64)
    if stepped_e:
        e, dd = np.concatenate(stepped_e), np.concatenate(stepped_d)
        actions[offsets[e] + dd] = np.concatenate(stepped_a)
    return StateTrajectories(states=states[order], weights=weights[order], episode=episode, t=t_idx[order],
                             offsets=offsets, horizon=H, reason=final_reason, steps=final_steps, actions=actions)
