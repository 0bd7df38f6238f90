"""What the imitation learners share: the expert's actions, transitions, sampled rollouts, history columns.

The demonstrations are the expert's counted states of docs/method.md §4, taken at the learned policies'
decision instants (every ``env.control_every`` frames and at the events of ``env.decide_on``): exactly
the states of the expert SVF. The expert's *action* at a decision is the one that best reproduces its
motion over the decision interval, :func:`~socialnav.env.replay.action_for_motion` of the state at the
decision and the expert's heading and speed at the next decision: the adapter the velocity baselines act
through (docs/method.md §5). :func:`socialnav.demos.svf.collect_states` records it
(``StateTrajectories.actions``).

A transition (s, a, s') joins two consecutive counted decisions of one episode. An episode that ends at
its goal or in a collision stays in its absorbing terminal state s_T until its horizon (the SVF weighs
s_T by the m decisions left, docs/method.md §4), i.e. m − 1 self-transitions s_T → s_T that no action
chooses (``action`` −1): AIRL's discriminator sees them like the SVF does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from socialnav.data.scene import Scene
from socialnav.demos.expert import ExpertData
from socialnav.demos.svf import ActFn, StateTrajectories, collect_states
from socialnav.env.actions import N_ACTIONS
from socialnav.env.replay import EnvParams
from socialnav.errors import InputError
from socialnav.features.core import FeatureSet
from socialnav.rl.a2c import sample_actions
from socialnav.rl.networks import PolicyNet


def demonstrations(scene: Scene, expert: ExpertData, params: EnvParams, features: FeatureSet) -> StateTrajectories:
    """The expert's counted decisions with its actions: the ground truth of ``expert.cols`` replayed again.

    The states are checked against ``expert.trajectories`` (the features stage's file), so the
    demonstrations an imitation learner fits are exactly those of the expert SVF; InputError if not.
    """
    tr = collect_states(scene, expert.cols, params, features)
    ref = expert.trajectories
    if (tr.states.shape != ref.states.shape or not np.array_equal(tr.states, ref.states)
            or not np.array_equal(tr.weights, ref.weights)):
        raise InputError(f"expert features of {expert.scene!r} ({expert.feature_set}) are not the replay of that scene "
                         "with these env and features params (stale features? rerun `socialnav features`)")
    return tr


def action_histogram(trajectories: StateTrajectories) -> np.ndarray:
    """Counts ``[35]`` of the actions taken at the stepped decisions (a = 7·i_v + i_h; 17 = keep)."""
    if trajectories.actions is None:
        raise ValueError("trajectories without actions (collect_states records them)")
    a = trajectories.actions
    return np.bincount(a[a >= 0], minlength=N_ACTIONS)


@dataclass(frozen=True)
class Transitions:
    """``M`` weighted transitions: ``states [M, D]`` and ``next_states [M, D]`` uint8 (features + terminal bits),
    ``actions [M]`` int64 (−1: an absorbing self-transition, chosen by no action), ``weights [M]`` float64
    (1 per decision; m − 1 for the absorbing tail of a terminal state counted m times)."""

    states: np.ndarray
    next_states: np.ndarray
    actions: np.ndarray
    weights: np.ndarray

    def __post_init__(self) -> None:
        M = self.states.shape[0] if isinstance(self.states, np.ndarray) and self.states.ndim == 2 else -1
        if M < 0 or self.states.dtype != np.uint8 or not isinstance(self.next_states, np.ndarray) \
                or self.next_states.shape != self.states.shape or self.next_states.dtype != np.uint8:
            raise ValueError(f"Transitions: expected uint8 states and next_states of one shape [M, D], got "
                             f"{getattr(self.states, 'shape', None)} and {getattr(self.next_states, 'shape', None)}")
        for name, kinds in (("actions", "iu"), ("weights", "f")):
            v = getattr(self, name)
            if not isinstance(v, np.ndarray) or v.shape != (M,) or v.dtype.kind not in kinds:
                raise ValueError(f"Transitions.{name}: expected shape ({M},) of kind {kinds!r}, got "
                                 f"{getattr(v, 'shape', None)} {getattr(v, 'dtype', type(v).__name__)}")

    @classmethod
    def concat(cls, parts: list[Transitions]) -> Transitions:
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                     ("states", "next_states", "actions", "weights")))


def transitions(tr: StateTrajectories) -> Transitions:
    """The transitions of counted trajectories (see the module docstring); ``tr.actions`` must be set."""
    if tr.actions is None:
        raise ValueError("transitions: trajectories without actions (collect_states records them)")
    n = tr.states.shape[0]
    nxt = np.arange(1, n + 1)
    stepped = (tr.actions >= 0) & (nxt < tr.offsets[tr.episode + 1])     # its successor is a counted state
    terminal = (tr.states[:, -2] > 0) | (tr.states[:, -1] > 0)
    absorbing = terminal & (tr.weights > 1)
    return Transitions(
        states=np.concatenate([tr.states[stepped], tr.states[absorbing]]),
        next_states=np.concatenate([tr.states[nxt[stepped]], tr.states[absorbing]]),
        actions=np.concatenate([tr.actions[stepped], np.full(int(absorbing.sum()), -1, np.int64)]),
        weights=np.concatenate([np.ones(int(stepped.sum())), tr.weights[absorbing] - 1.0]))


def sampling_actor(policy: PolicyNet, rng: np.random.Generator, device: str | torch.device = "cpu") -> ActFn:
    """``act(obs, phi) -> actions [B]`` drawn from the policy's softmax with ``rng`` (the solver's own sampling,
    :func:`~socialnav.rl.a2c.sample_actions`)."""

    def act(obs, phi: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            logits, _ = policy(torch.from_numpy(np.ascontiguousarray(phi)).to(device=device, dtype=torch.float32))
            probs = torch.softmax(logits.double(), dim=-1).cpu().numpy()
        return sample_actions(probs, rng)

    return act
