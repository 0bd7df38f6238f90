"""Batched synchronous advantage actor-critic (docs/method.md §4 "Policy solver", paper Sec. V-B).

B episodes run in lock-step in the replay environment (B = all training pedestrians: 430
for students003). One :meth:`A2C.update` rolls every episode ``n_steps`` steps forward,
then takes one gradient step on the n-step bootstrapped advantage (cleanrl-style
preallocated ``[n_steps, B, ...]`` storage, ``b_`` prefixes for the flattened batch):

    loss = −mean(A · log π(a|s)) + value_coef · mean((G − V(s))²) − entropy_coef · mean(H[π(·|s)])

with G the n-step return bootstrapped from V at the end of the rollout (0 after an episode
ends) and A = G − V(s).

Rewards. The reward of a transition is the reward of the state it reaches, supplied by a
``reward_fn(state_vectors uint8 [B, F+2], transition) -> float32 [B]``. Absorbing terminal
states (goal, collision) keep paying their reward until the horizon H_p, exactly as the SVF
counts them (weight H_p − t): an episode that terminates at step t with terminal reward r_T
is credited r_T·(1 − γ^m)/(1 − γ), m = H_p − t, the closed form of the absorbing tail, and
bootstraps 0 after it. So dying early is never a way to escape a negative reward. Truncation
at H_p bootstraps 0 as well (the horizon is part of the task), and the state reached at
t = H_p pays nothing: the SVF counts steps 0 … H_p − 1 only.

Episodes that end restart at once from the next pedestrian of a deterministic queue that
cycles over the training columns in order; the restart is a reset of those slots only,
spliced into the batch state, with no Python loop over episodes. That environment half (the
slots, the queue, the rewards with their absorbing tail) is :class:`socialnav.rl.slots.EpisodeSlots`,
shared with the Gymnasium adapter and the SB3 PPO solver, so the three solve one MDP.
"""

from __future__ import annotations

import copy
from collections.abc import Callable

import numpy as np
import torch
from torch.nn import functional as F

from socialnav.config import RlConfig
from socialnav.data.scene import Scene
from socialnav.env import kernels
from socialnav.env.replay import EnvParams, EnvState, Observation, Reason
from socialnav.features.core import FeatureSet, RowTable
from socialnav.rl.acting import greedy_actions
from socialnav.rl.networks import PolicyNet
from socialnav.rl.slots import EpisodeSlots, RewardFn
from socialnav.rl.solver import SolverStats


def sample_actions(probs: np.ndarray, rng: np.random.Generator, index: np.ndarray | None = None) -> np.ndarray:
    """One action per row of ``probs [U, A]`` (or, given ``index [B]``, per row of ``probs[index]``) by inverse-CDF
    sampling with one uniform per row, drawn from ``rng``: ``[B]`` int64."""
    return sample_from_cdf(np.cumsum(probs, axis=1), rng, index)


def sample_from_cdf(cdf: np.ndarray, rng: np.random.Generator, index: np.ndarray | None = None) -> np.ndarray:
    """:func:`sample_actions` of the distributions whose cumulative sums ``np.cumsum(probs, axis=1)`` are ``cdf``
    (A2C sums each distinct state's once a rollout)."""
    if index is None:
        index = np.arange(cdf.shape[0])
    return kernels.sample_rows(cdf, index, rng.random(index.shape[0]))


class A2C:
    """Synchronous A2C over B lock-step episodes of one scene; owns the Adam optimiser and the episode queue.

    Args:
        scene, cols: the scene and its training pedestrian columns ``[n]`` (the restart queue cycles over them).
        params: environment constants (training episodes terminate on collision when
            ``params.terminate_on_collision``).
        features: the feature set; the policy sees ``features(obs)``, the reward the state vector
            (features + terminal bits).
        policy: the actor-critic network (updated in place).
        cfg: lr, discount (gamma or horizon_s), n_steps (decisions), GAE lambda, entropy/value
            coefficients, gradient clip.
        reward_fn: reward of reached states (see module docstring).
        rng: draws the actions (the only randomness of a rollout).
        batch: B, the number of lock-step episodes (default: one per training column).
        order: the slots' queue cycle (default: the training columns in order).
    """

    def __init__(self, scene: Scene, cols: np.ndarray, params: EnvParams, features: FeatureSet, policy: PolicyNet,
                 cfg: RlConfig, reward_fn: RewardFn, rng: np.random.Generator, *, batch: int | None = None,
                 order: np.ndarray | None = None, device: str | torch.device = "cpu") -> None:
        self.scene, self.params, self.features, self.policy = scene, params, features, policy
        self.cfg, self.reward_fn, self.rng, self.device = cfg, reward_fn, rng, torch.device(device)
        self.gamma = cfg.discount(params.dt * params.control_every)
        # The environment half: B lock-step episodes restarted from the cyclic pedestrian queue.
        self.slots = EpisodeSlots(scene, cols, params, features, reward_fn, self.gamma, batch=batch, order=order)
        self.slots.restart()
        self.batch = self.slots.batch
        self.optimizer = torch.optim.Adam(policy.parameters(), lr=cfg.lr)
        n, B, Fd = cfg.n_steps, self.batch, features.dim
        # The rollout's distinct feature vectors (uint8, exact) and, per step, each slot's index among them: the
        # policy runs once per distinct state of a rollout, and the update's loss on those rows only.
        self.table = RowTable(Fd, capacity=(n + 1) * B)
        self.index = np.zeros((n, B), dtype=np.int64)
        self._cdf = np.zeros(((n + 1) * B, policy.action_head.out_features))   # float64, per distinct state
        self._value = torch.zeros((n + 1) * B, dtype=torch.float32)
        self.actions = torch.zeros((n, B), dtype=torch.int64)
        self.rewards = torch.zeros((n, B), dtype=torch.float32)
        self.dones = torch.zeros((n, B), dtype=torch.float32)
        self.values = torch.zeros((n, B), dtype=torch.float32)

    @property
    def state(self) -> EnvState:
        """The in-flight episodes ``[B]``."""
        assert self.slots.state is not None   # __init__ restarts the slots
        return self.slots.state

    @property
    def obs(self) -> np.ndarray:
        """``[n, B, F]`` uint8: the features each slot's policy saw at each step of the last rollout."""
        return self.table.distinct[self.index]

    @property
    def queue(self) -> int:
        """Episodes started so far: queue item q is the pedestrian ``cols[q % n]``."""
        return self.slots.queue

    # ------------------------------------------------------------------ rollout + update
    @torch.no_grad()
    def _rollout(self) -> tuple[torch.Tensor, np.ndarray]:
        """Fill the rollout storage; return the bootstrap values ``[B]`` and the ended episodes per Reason ``[4]``."""
        outcomes = np.zeros(4, np.int64)
        self.table.clear()
        for i in range(self.cfg.n_steps):
            index = self._observe(self.slots.phi)
            self.index[i] = index
            self.values[i] = self._value[torch.from_numpy(index)]
            actions = sample_from_cdf(self._cdf[:self.table.count], self.rng, index)
            step = self.slots.step(actions)
            self.actions[i] = torch.from_numpy(actions)
            self.rewards[i] = torch.from_numpy(step.reward)
            self.dones[i] = torch.from_numpy(step.ended.astype(np.float32))
            if step.ended.any():          # restart at once: no slot waits absorbed between decisions
                slots = np.flatnonzero(step.ended)
                outcomes += np.bincount(step.reason[slots], minlength=4)
                self.slots.restart_slots(slots)
        return self._value[torch.from_numpy(self._observe(self.slots.phi))], outcomes

    def _observe(self, phi: np.ndarray) -> np.ndarray:
        """Index ``[B]`` of each slot's features among the rollout's distinct states, running the policy on the
        states not met before in this rollout (its weights do not change inside one)."""
        start = self.table.count
        index = self.table.add(phi)
        if self.table.count > start:
            new = torch.from_numpy(self.table.distinct[start:]).to(self.device, torch.float32)
            logits, value = self.policy(new)
            self._cdf[start:self.table.count] = np.cumsum(torch.softmax(logits.double(), dim=-1).cpu().numpy(), axis=1)
            self._value[start:self.table.count] = value.cpu()
        return index

    def returns(self, next_value: torch.Tensor) -> torch.Tensor:
        """Targets of the value head ``[n, B]``, 0 after an episode ends.

        λ = 1: n-step bootstrapped returns G_i = r_i + γ G_{i+1}. λ < 1: GAE(λ),
        A_i = δ_i + γλ A_{i+1} with δ_i = r_i + γ V_{i+1} − V_i, and G_i = A_i + V_i.
        """
        gamma, lam = self.gamma, self.cfg.gae_lambda
        out = torch.zeros_like(self.rewards)
        if lam == 1.0:
            running = next_value
            for i in reversed(range(self.cfg.n_steps)):
                running = self.rewards[i] + gamma * running * (1.0 - self.dones[i])
                out[i] = running
            return out
        adv = torch.zeros_like(next_value)
        for i in reversed(range(self.cfg.n_steps)):
            nxt = next_value if i == self.cfg.n_steps - 1 else self.values[i + 1]
            live = 1.0 - self.dones[i]
            delta = self.rewards[i] + gamma * nxt * live - self.values[i]
            adv = delta + gamma * lam * live * adv
            out[i] = adv + self.values[i]
        return out

    def update(self) -> tuple[float, float, float, np.ndarray]:
        """One rollout of n_steps and one gradient step: ``(policy_loss, value_loss, entropy, outcomes[4])``."""
        next_value, outcomes = self._rollout()
        returns = self.returns(next_value)
        # The loss's networks run on the rollout's distinct feature vectors (about a quarter of its n × B rows),
        # forward and backward; each row's log-probabilities and value are gathered from its distinct state.
        rows = torch.from_numpy(self.index.reshape(-1)).to(self.device)
        logits, values = self.policy(torch.from_numpy(self.table.distinct).to(self.device, torch.float32))
        logp_distinct = F.log_softmax(logits, dim=-1)
        entropy_distinct = -(logp_distinct.exp() * logp_distinct).sum(-1)
        b_actions = self.actions.reshape(-1).to(self.device)
        b_returns = returns.reshape(-1).to(self.device)
        b_values = values[rows]
        entropy = entropy_distinct[rows].mean()
        chosen = logp_distinct[rows, b_actions]
        advantages = (b_returns - b_values).detach()
        policy_loss = -(advantages * chosen).mean()
        value_loss = F.mse_loss(b_values, b_returns)
        loss = policy_loss + self.cfg.value_coef * value_loss - self.cfg.entropy_coef * entropy
        self.optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.policy.parameters(), self.cfg.max_grad_norm)
        self.optimizer.step()
        return float(policy_loss.detach()), float(value_loss.detach()), float(entropy.detach()), outcomes

    def train(self, n_updates: int) -> SolverStats:
        """``n_updates`` updates; mean losses and the ended training episodes (NaN losses when n_updates = 0)."""
        losses = np.full((max(n_updates, 1), 3), np.nan)
        outcomes = np.zeros(4, np.int64)
        for k in range(n_updates):
            pl, vl, ent, out = self.update()
            losses[k] = (pl, vl, ent)
            outcomes += out
        mean = losses.mean(axis=0)
        return SolverStats(policy_loss=float(mean[0]), value_loss=float(mean[1]), entropy=float(mean[2]),
                        episodes=int(outcomes[1:].sum()), goals=int(outcomes[Reason.GOAL]),
                        collisions=int(outcomes[Reason.COLLISION]), timeouts=int(outcomes[Reason.TIMEOUT]))

    # ------------------------------------------------------------------ checkpoint
    def state_dict(self) -> dict:
        """Optimiser, queue and the in-flight episodes (tensors and ints only: loadable with weights_only)."""
        return {
            "optimizer": copy.deepcopy(self.optimizer.state_dict()),   # a snapshot: Adam updates its state in place
            **self.slots.state_dict(),
        }

    def load_state_dict(self, sd: dict) -> None:
        self.optimizer.load_state_dict(sd["optimizer"])
        self.slots.load_state_dict(sd)


def greedy_actor(policy: PolicyNet,
                 device: str | torch.device = "cpu") -> Callable[[Observation, np.ndarray], np.ndarray]:
    """``act(obs, phi) -> actions [B]``: the argmax action of ``policy`` on the features (for SVF rollouts)."""

    def act(obs: Observation, phi: np.ndarray) -> np.ndarray:
        return greedy_actions(policy, phi, device)

    return act
