"""The learned policies (irl_*, rl_risk): greedy argmax of a PolicyNet over the features of the observation."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import torch

from socialnav.control.base import Controller, DecisionSchedule
from socialnav.data.scene import Scene
from socialnav.env.replay import EnvParams, EnvState, Observation
from socialnav.features.core import FeatureSet
from socialnav.rl.acting import greedy_actions
from socialnav.rl.networks import PolicyNet, RewardNet


class LearnedPolicy(Controller):
    """Deterministic evaluation of a trained policy (docs/method.md §6: "the argmax action").

    ``reward_net`` (IRL methods) is carried along so the rollout can record the learned
    reward of every visited state.

    The policy decides on its training schedule (:class:`~socialnav.control.base.DecisionSchedule`):
    every ``env.control_every`` frames and at the events of ``env.decide_on``, keeping course and
    speed in between exactly as in training (:func:`socialnav.env.replay.step_decision`); the
    orientation-change feature at a decision compares the heading with the one at the previous
    decision, as in training.
    """

    feature_set: FeatureSet   # always set (Controller's may be None)

    def __init__(self, env: EnvParams, name: str, policy: PolicyNet, feature_set: FeatureSet,
                 reward_net: RewardNet | None = None, device: str = "cpu") -> None:
        super().__init__(env)
        if policy.feature_dim != feature_set.dim:
            raise ValueError(f"{name}: policy expects {policy.feature_dim} features, "
                             f"feature set {feature_set.name!r} has {feature_set.dim}")
        self.name = name
        self.device = torch.device(device)
        self.policy = policy.to(self.device).eval()
        self.feature_set = feature_set
        self.reward_net = None if reward_net is None else reward_net.to(self.device).eval()
        self.control_every = env.control_every
        self.schedule = DecisionSchedule(env.control_every, feature_set.events, feature_set)
        self._decision_heading: np.ndarray | None = None   # [B] heading at each episode's last decision

    def reset(self, scene: Scene, state: EnvState) -> None:
        super().reset(scene, state)
        self.schedule.reset(state)
        self._decision_heading = state.prev_heading.copy()

    def take(self, idx: np.ndarray) -> None:
        self.schedule.take(idx)
        if self._decision_heading is not None:
            self._decision_heading = self._decision_heading[idx]

    def _greedy(self, phi: np.ndarray) -> np.ndarray:
        return greedy_actions(self.policy, np.asarray(phi, np.uint8), self.device)

    @property
    def hold_frames(self) -> int | None:
        return self.control_every if self.feature_set.events is None else None

    def act(self, obs: Observation, state: EnvState, features: np.ndarray | None = None) -> np.ndarray:
        if self.control_every == 1 and self.feature_set.events is None:
            return self._greedy(self.feature_set(obs) if features is None else features)
        decide = self.schedule.decide(obs, state, features)
        actions = np.full(state.batch, self.env.actions.keep, np.int64)
        if decide.any():
            prev = self._decision_heading if self._decision_heading is not None else obs.prev_heading
            phi = self.feature_set(replace(obs, prev_heading=np.where(decide, prev, obs.prev_heading)))
            actions = np.where(decide, self._greedy(phi), actions)
            self._decision_heading = np.where(decide, state.heading, prev)
        return actions

    @property
    def has_reward(self) -> bool:
        return self.reward_net is not None

    @torch.no_grad()
    def reward(self, states: np.ndarray) -> np.ndarray:
        """Learned reward ``[N]`` float32 of state vectors ``[N, F + 2]`` (features + terminal bits)."""
        if self.reward_net is None:
            raise ValueError(f"{self.name}: no reward net")
        x = torch.as_tensor(states, dtype=torch.float32, device=self.device)
        return self.reward_net(x).cpu().numpy().astype(np.float32)
