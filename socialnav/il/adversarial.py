"""GAIL (``gail_risk``, Ho & Ermon 2016) and AIRL (``airl_risk``, Fu et al. 2018) on the MEDIRL state vectors.

Both are adversarial imitation: a discriminator D tells the expert's samples from the agent's, and
the policy is trained by the configured solver (``rl.solver``: this project's A2C or SB3's PPO,
:func:`socialnav.rl.factory.make_solver`, exactly as MEDIRL's inner loop) on a reward made of D.
Iteration k:

  1. k ≥ 1: ``rl_updates_per_iter`` solver updates on the current discriminator's reward (the policy
     is warm-started; the reward is read at every decision, docs/method.md §4's absorbing tail
     included);
  2. the greedy rollout of every training pedestrian: the history row (SVF difference, goal rate, ...,
     the same columns as MEDIRL's, so `select` and the report read them alike);
  3. ``agent_rollouts`` *sampled* lock-step rollouts of every training pedestrian with the current
     policy, counted like the expert's demonstrations (absorbing terminal states weighted by the
     decisions left, docs/method.md §4): the agent's samples;
  4. ``disc_steps`` full-batch Adam steps of the discriminator on the expert's samples (label 1) against
     these agent samples (label 0), each side weighted by its own visitation (cross-entropy).

Discriminator and policy updates interleave, one block each per iteration; iteration 0 is the initial
policy (no solver update) followed by the first discriminator update, so iteration 1's policy already
trains on an informative reward. Checkpoint k holds the policy of row k and the discriminator after
iteration k's update (what iteration k + 1 trains on).

Why agent samples from rollouts collected here rather than from the solver's own rollouts: the
solver's n-step rollouts are slices of episodes restarted from a queue, with no absorbing tail, so
their state distribution is not the one the expert's samples have; a rollout from every training
pedestrian's start, counted with the SVF's weights, compares like with like, and it is the same for
A2C and PPO. The rollouts are sampled (not greedy) because GAIL and AIRL match the occupancy of the
stochastic policy the solver optimises.

**GAIL** (:class:`Gail`): a state-only D(s) = σ(l(s)) on the state vectors of the MEDIRL reward
(features + ``at_goal`` / ``collided`` bits), l a :class:`~socialnav.rl.networks.RewardNet`-shaped
net with a linear output (the logit). Expert samples: the expert SVF μ_D; agent samples: the sampled
rollouts' SVF μ_π. Loss Σ_s μ_D(s)·softplus(−l(s)) + μ_π(s)·softplus(l(s)) (binary cross-entropy),
whose optimum is l(s) = log μ_D(s)/μ_π(s). The policy's reward of a reached state is
``gail.reward: positive`` (the default), −log(1 − D) = softplus(l(s)) ≥ 0 (Ho & Ermon's cost log D with
the labels swapped), or ``logit``, log D − log(1 − D) = l(s), that log-ratio: negative on every state
only the agent visits, including those between its start and the expert's, which can trap the policy
short of them (docs/ablations.md, "Imitation-learning baselines").

**AIRL** (:class:`Airl`): state-only reward g(s) and shaping h(s), two RewardNet-shaped nets
(``airl.reward_output``: tanh by default, bounded like MEDIRL's reward; linear as Fu et al.),
f(s, s') = g(s) + γ·h(s') − h(s) with γ the solver's discount per decision, and
Fu et al.'s discounted discriminator D(s, a, s') = exp f / (exp f + π(a|s)), i.e.
logit D = f(s, s') − log π(a|s) with the current policy's probability (held fixed during the
discriminator steps). Expert samples: the demonstrations' transitions, a = the expert's action of
the behaviour-cloning mapping (:mod:`socialnav.il.demos`); agent samples: the sampled rollouts'
transitions. An absorbing self-transition s_T → s_T is chosen by no action (π = 1, log π = 0) and
weighs the m − 1 decisions its terminal state is counted beyond the first. The policy's reward of a
transition is f(s, s') − w·log π(a|s), w = ``airl.entropy_weight`` (w = 1: log D − log(1 − D), Fu et
al.'s; the default 0.1, measured in docs/ablations.md); a transition into a terminal state s_T is
paid its own reward and then, discounted, the absorbing tail's g(s_T) + (γ − 1)·h(s_T) per decision
left. **The learned g is the method's reward**: the checkpoint's ``reward`` net, recorded along the
evaluation episodes like MEDIRL's R (``MethodSpec.learns_reward``).
"""

from __future__ import annotations

import copy
import math

import numpy as np
import torch
from torch.nn import functional as F

from socialnav.config import AirlConfig, GailConfig, RlConfig
from socialnav.data.scene import Scene
from socialnav.demos.expert import ExpertData
from socialnav.demos.svf import SVF, StateTrajectories, align, collect_states, unique_index
from socialnav.env.replay import EnvParams, Reason
from socialnav.features.core import FeatureSet
from socialnav.il.demos import Transitions, demonstrations, sampling_actor, transitions
from socialnav.rl.factory import make_solver
from socialnav.rl.networks import RewardNet
from socialnav.rl.slots import RewardFn, Transition, transition_weight
from socialnav.training import (
    POLICY_KEYS,
    TrainerBase,
    check_finite,
    hint,
    load_solver_state,
    outcome_row,
    solver_state,
    suspect,
)


def _tensor(x: np.ndarray, device: torch.device) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(x)).to(device=device, dtype=torch.float32)


def _l2(nets: list[torch.nn.Module]) -> torch.Tensor:
    return sum((p * p).sum() for net in nets for name, p in net.named_parameters() if name.endswith("weight"))


# ----------------------------------------------------------------------------- the two losses
def gail_loss(logits: torch.Tensor, mu_expert: torch.Tensor, mu_agent: torch.Tensor) -> torch.Tensor:
    """GAIL's discriminator loss on aligned states ``[U]``: Σ μ_D·softplus(−l) + μ_π·softplus(l) (weighted BCE,
    expert = 1; its optimum is l = log μ_D/μ_π, and 0, D = 0.5, where the two visit a state equally)."""
    return (mu_expert * F.softplus(-logits) + mu_agent * F.softplus(logits)).sum()


def airl_logits(g: torch.Tensor, h: torch.Tensor, h_next: torch.Tensor, log_pi: torch.Tensor,
                gamma: float) -> torch.Tensor:
    """logit D(s, a, s') = f(s, s') − log π(a|s), f = g(s) + γ·h(s') − h(s) (Fu et al. 2018, Eq. 4 state-only)."""
    return g + gamma * h_next - h - log_pi


def airl_loss(logits_expert: torch.Tensor, w_expert: torch.Tensor, logits_agent: torch.Tensor,
              w_agent: torch.Tensor) -> torch.Tensor:
    """AIRL's discriminator loss: Σ w_E·softplus(−logit_E) + w_A·softplus(logit_A), weights normalised per side."""
    return ((w_expert / w_expert.sum()) * F.softplus(-logits_expert)).sum() + \
        ((w_agent / w_agent.sum()) * F.softplus(logits_agent)).sum()


# ----------------------------------------------------------------------------- the shared trainer
class Adversarial(TrainerBase):
    """The loop of the module docstring; :class:`Gail` and :class:`Airl` supply the discriminator.

    Args:
        scene: the training scene; ``expert`` its demonstrations (training columns = ``expert.cols``).
        params, features: environment constants and the feature set of ``expert``.
        cfg: the gail or airl params section; ``rl`` the solver's.
        rng: draws the solver's actions, then the sampled rollouts' (one stream); ``generator`` the initial
            weights (policy first, then the discriminator's nets).
    """

    section = ""                     # the params section, for error messages
    net_names: tuple[str, ...] = ()  # the discriminator's nets, in the order of ``build``: checkpoint keys
    cfg: GailConfig | AirlConfig

    def __init__(self, scene: Scene, expert: ExpertData, params: EnvParams, features: FeatureSet,
                 cfg: GailConfig | AirlConfig, rl: RlConfig, *, rng: np.random.Generator,
                 generator: torch.Generator, device: str | torch.device = "cpu",
                 pool_sample: int | None = None) -> None:
        super().__init__(scene, expert, params, features, rl, rng=rng, generator=generator, device=device,
                         pool_sample=pool_sample)
        self.cfg = cfg
        self.gamma = rl.discount(params.dt * params.control_every)
        self.nets = self.build(features.dim + 2, generator)
        params_ = [p for net in self.nets for p in net.parameters()]
        self.disc_optimizer = torch.optim.Adam(params_, lr=cfg.disc_lr)
        self.solver = make_solver(scene, self.cols, params, features, self.policy, rl, self.reward_fn(), rng,
                                  device=self.device, **self.solver_slots())

    # what a subclass supplies
    def build(self, state_dim: int, generator: torch.Generator) -> list[RewardNet]:
        raise NotImplementedError

    def reward_fn(self) -> RewardFn:
        raise NotImplementedError

    def state_reward(self, vectors: np.ndarray) -> np.ndarray:
        """The reward of state vectors ``[N, F + 2]`` for the history's ``mean_return``."""
        raise NotImplementedError

    def discriminator_update(self, samples: list[StateTrajectories], expert: ExpertData | None = None) -> dict:
        """The discriminator's steps on the agent's ``samples`` against ``expert`` (this iteration's
        demonstrations: every one (None), or ``train.pool_sample``'s draw)."""
        raise NotImplementedError

    def agent_samples(self, cols: np.ndarray | None = None) -> list[StateTrajectories]:
        """``agent_rollouts`` sampled rollouts from every training pedestrian's start (module docstring, step 3),
        or from ``cols``."""
        act = sampling_actor(self.policy, self.rng, self.device)
        return [collect_states(self.scene, self.cols if cols is None else cols, self.params, self.features, act=act)
                for _ in range(self.cfg.agent_rollouts)]

    def run_iteration(self) -> dict:
        """The next iteration (module docstring) and its history row; :class:`~socialnav.training.Diverged`
        the first time a loss, the return or a weight is not finite (no NaN model is written)."""
        k = self.iteration + 1
        losses = (math.nan,) * 3
        if k > 0:
            stats = self.solver.train(self.cfg.rl_updates_per_iter)
            losses = (stats.policy_loss, stats.value_loss, stats.entropy)
        cols, expert = self.iteration_sample()   # every pedestrian, or train.pool_sample's draw
        tr = self.greedy_rollout(cols)
        row = outcome_row(k, tr, expert, self.state_reward, losses)
        checked = {"mean return": row["mean_return"], "SVF difference": row["svf_diff"]}
        if k > 0 and self.cfg.rl_updates_per_iter > 0:
            checked |= {"solver policy loss": losses[0], "solver value loss": losses[1], "solver entropy": losses[2]}
        policy_keys = [suspect("rl", self.rl, *POLICY_KEYS)]
        if "entropy_weight" in type(self.cfg).model_fields:       # AIRL's -w log pi term is the policy's reward
            policy_keys.append(suspect(self.section, self.cfg, "entropy_weight"))
        check_finite(k, checked, self.policy, "policy", hint(*policy_keys))
        samples = self.agent_samples(cols)
        row["sample_goal_rate"] = float(np.mean([np.mean(s.reason == Reason.GOAL) for s in samples]))
        row["sample_collision_rate"] = float(np.mean([np.mean(s.reason == Reason.COLLISION) for s in samples]))
        row |= self.discriminator_update(samples, expert)
        for net, name in zip(self.nets, self.net_names):
            check_finite(k, {"discriminator loss": row["disc_loss"]}, net, name,
                         hint(suspect(self.section, self.cfg, "disc_lr", "disc_l2")))
        self.iteration = k
        return row

    def _disc_steps(self, loss_fn) -> float:
        """``disc_steps`` Adam steps on ``loss_fn() (+ disc_l2 · ‖W‖²)``; the mean loss over the steps."""
        total = 0.0
        for _ in range(self.cfg.disc_steps):
            loss = loss_fn()
            total += float(loss.detach())
            if self.cfg.disc_l2 > 0:
                loss = loss + self.cfg.disc_l2 * _l2(self.nets)
            self.disc_optimizer.zero_grad()
            loss.backward()
            self.disc_optimizer.step()
        return total / self.cfg.disc_steps

    # ------------------------------------------------------------------ checkpoint
    def own_state(self) -> dict:
        solver = solver_state(self.solver)
        return {"discriminator": {name: net.state_dict() for name, net in zip(self.net_names, self.nets)},
                "policy_optimizer": solver["policy_optimizer"],
                "discriminator_optimizer": copy.deepcopy(self.disc_optimizer.state_dict()),
                "solver": solver["solver"]}

    def load_own_state(self, sd: dict) -> None:
        for name, net in zip(self.net_names, self.nets):
            net.load_state_dict(sd["discriminator"][name])
        self.disc_optimizer.load_state_dict(sd["discriminator_optimizer"])
        load_solver_state(self.solver, sd)


# ----------------------------------------------------------------------------- GAIL
class Gail(Adversarial):
    """GAIL with a state-only discriminator (module docstring); ``cfg`` the gail section."""

    section = "gail"
    net_names = ("discriminator",)
    cfg: GailConfig

    def build(self, state_dim: int, generator: torch.Generator) -> list[RewardNet]:
        # The output layer starts at zero (RewardNet): D ≡ 0.5 before the first update.
        self.disc = RewardNet(state_dim, self.cfg.disc_hidden, generator=generator, output="linear").to(self.device)
        self.reward_net = None      # D is not a reward of the method: the checkpoint's reward is None
        return [self.disc]

    @property
    def hidden(self) -> dict:
        return {"policy": self.rl.hidden, "reward": None, "reward_output": None, "discriminator": self.cfg.disc_hidden}

    @torch.no_grad()
    def state_reward(self, vectors: np.ndarray) -> np.ndarray:
        """log D − log(1 − D) = l(s) (``logit``) or −log(1 − D) = softplus(l(s)) (``positive``), ``[N]`` float32."""
        logits = self.disc(_tensor(vectors, self.device))
        r = logits if self.cfg.reward == "logit" else F.softplus(logits)
        return r.cpu().numpy().astype(np.float32)

    def reward_fn(self) -> RewardFn:
        def reward(vectors: np.ndarray, transition: Transition | None = None) -> np.ndarray:
            return self.state_reward(vectors)

        return reward

    def discriminator_update(self, samples: list[StateTrajectories], expert: ExpertData | None = None) -> dict:
        agent = SVF.from_counts(np.concatenate([s.states for s in samples]),
                                np.concatenate([s.weights for s in samples]),
                                float(sum(s.weights.sum() for s in samples)))
        states, mu_agent, mu_expert = align(agent, (self.expert if expert is None else expert).svf)
        x = _tensor(states, self.device)
        mu_a, mu_e = torch.from_numpy(mu_agent).to(x), torch.from_numpy(mu_expert).to(x)
        loss = self._disc_steps(lambda: gail_loss(self.disc(x), mu_e, mu_a))
        with torch.no_grad():
            d = torch.sigmoid(self.disc(x))
        return {"disc_loss": loss, "disc_expert": float((mu_e * d).sum()), "disc_agent": float((mu_a * d).sum())}


# ----------------------------------------------------------------------------- AIRL
class Airl(Adversarial):
    """AIRL with a state-only reward g and shaping h (module docstring); ``cfg`` the airl section."""

    section = "airl"
    net_names = ("g", "h")
    cfg: AirlConfig

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        # The expert's transitions with its behaviour-cloning actions, fixed for the whole run.
        self.expert_transitions = transitions(demonstrations(self.scene, self.expert, self.params, self.features))

    def build(self, state_dim: int, generator: torch.Generator) -> list[RewardNet]:
        # Output layers start at zero (RewardNet): f ≡ 0 before the first update.
        out = self.cfg.reward_output
        self.g = RewardNet(state_dim, self.cfg.reward_hidden, generator=generator, output=out).to(self.device)
        self.h = RewardNet(state_dim, self.cfg.shaping_hidden, generator=generator, output=out).to(self.device)
        self.reward_net = self.g    # the learned reward: the checkpoint's ``reward``
        return [self.g, self.h]

    @property
    def hidden(self) -> dict:
        return {"policy": self.rl.hidden, "reward": self.cfg.reward_hidden, "reward_output": self.cfg.reward_output,
                "shaping": self.cfg.shaping_hidden}

    @torch.no_grad()
    def state_reward(self, vectors: np.ndarray) -> np.ndarray:
        """The learned reward g(s) of state vectors ``[N, F + 2]``, float32."""
        return self.g(_tensor(vectors, self.device)).cpu().numpy().astype(np.float32)

    @torch.no_grad()
    def log_pi(self, features: np.ndarray, actions: np.ndarray) -> torch.Tensor:
        """log π(a|s) ``[M]`` of the current policy on ``features [M, F]``; 0 where ``actions`` is −1 (absorbing)."""
        logits, _ = self.policy(_tensor(features, self.device))
        logp = F.log_softmax(logits, dim=-1)
        a = torch.from_numpy(np.maximum(actions, 0)).to(self.device)
        chosen = logp.gather(1, a[:, None]).squeeze(1)
        return torch.where(torch.from_numpy(actions >= 0).to(self.device), chosen, torch.zeros_like(chosen))

    def reward_fn(self) -> RewardFn:
        gamma, k = self.gamma, self.params.control_every
        F_dim = self.features.dim

        @torch.no_grad()
        def reward(vectors: np.ndarray, transition: Transition) -> np.ndarray:
            # s: the state before the step; live slots are not terminal, so its two bits are 0 (slots pay 0
            # for slots that were already absorbed).
            B = vectors.shape[0]
            prev = np.zeros_like(vectors)
            prev[:, :F_dim] = transition.prev_features
            x = _tensor(np.concatenate([prev, vectors]), self.device)
            g, h = self.g(x), self.h(x)
            log_pi = self.log_pi(transition.prev_features, transition.actions)
            r0 = airl_logits(g[:B], h[:B], h[B:], self.cfg.entropy_weight * log_pi, gamma)
            # A terminal s_T pays r0 once, then its absorbing tail g(s_T) + (γ − 1) h(s_T) for the m − 1 decisions
            # left; the slots multiply the returned reward by W = Σ_{j<m} γ^j, so return (r0 + (W − 1) r_abs) / W.
            w = torch.from_numpy(transition_weight(transition.state, gamma, k)).to(r0)
            terminal = torch.from_numpy((vectors[:, -2] > 0) | (vectors[:, -1] > 0)).to(self.device)
            r_abs = g[B:] + (gamma - 1.0) * h[B:]
            tail = (r0 + (w - 1.0) * r_abs) / torch.where(w > 0, w, torch.ones_like(w))
            return torch.where(terminal & (w > 0), tail, r0).cpu().numpy().astype(np.float32)

        return reward

    def _logits(self, index: np.ndarray, next_index: np.ndarray, log_pi: torch.Tensor, g: torch.Tensor,
                h: torch.Tensor) -> torch.Tensor:
        """logit D of transitions whose states are rows ``index`` / ``next_index`` of the distinct states."""
        i, j = torch.from_numpy(index).to(self.device), torch.from_numpy(next_index).to(self.device)
        return airl_logits(g[i], h[i], h[j], log_pi, self.gamma)

    def discriminator_update(self, samples: list[StateTrajectories], expert: ExpertData | None = None) -> dict:
        # The expert side is every demonstration's transitions (fixed for the run), also under train.pool_sample.
        demos, agent = self.expert_transitions, Transitions.concat([transitions(s) for s in samples])
        # Every distinct state once through g and h; the transitions index into them.
        states, idx = unique_index(np.concatenate([demos.states, demos.next_states, agent.states,
                                                   agent.next_states]))
        ne, na = len(demos.weights), len(agent.weights)
        ie, je, ia, ja = np.split(idx, np.cumsum([ne, ne, na]))
        x = _tensor(states, self.device)
        lp_e = self.log_pi(demos.states[:, :self.features.dim], demos.actions)
        lp_a = self.log_pi(agent.states[:, :self.features.dim], agent.actions)
        w_e, w_a = (torch.from_numpy(t.weights).to(x) for t in (demos, agent))

        def loss() -> torch.Tensor:
            g, h = self.g(x), self.h(x)
            return airl_loss(self._logits(ie, je, lp_e, g, h), w_e, self._logits(ia, ja, lp_a, g, h),
                             w_a)

        value = self._disc_steps(loss)
        with torch.no_grad():
            g, h = self.g(x), self.h(x)
            d_e = torch.sigmoid(self._logits(ie, je, lp_e, g, h))
            d_a = torch.sigmoid(self._logits(ia, ja, lp_a, g, h))
        return {"disc_loss": value, "disc_expert": float((w_e * d_e).sum() / w_e.sum()),
                "disc_agent": float((w_a * d_a).sum() / w_a.sum())}
