"""Stable-Baselines3 PPO as the policy solver (``rl.solver: sb3_ppo``; the ``sb3`` extra).

:class:`SB3PPO` is a :class:`~socialnav.rl.solver.PolicySolver` like A2C (``train(n_updates) ->
SolverStats``, ``state_dict``, ``load_state_dict``, ``batch``, ``policy``), so
:class:`socialnav.irl.medirl.Medirl` runs it as the RL baseline's solver and as MEDIRL's inner
solver unchanged. It solves the same MDP as A2C:

- the environment is :class:`~socialnav.rl.slots.EpisodeSlots` (A2C's lock-step slots, queue,
  control interval and rewards, absorbing tail included), behind SB3's own VecEnv API
  (:class:`SlotsVecEnv`: same-step restarts, ``infos[i]["terminal_observation"]``); the horizon
  H_p is part of the task, as in A2C, so truncations are not bootstrapped
  (``TimeLimit.truncated`` stays False);
- the network *is* the run's :class:`~socialnav.rl.networks.PolicyNet`: :class:`PolicyNetPolicy`
  is an SB3 ``ActorCriticPolicy`` whose features extractor is the PolicyNet's shared F → hidden
  ELU layer and whose action and value nets are its two heads (the same modules, no copy), so
  checkpoints, ``load_policy``, the learned controller and evaluation see a plain PolicyNet;
- the shared knobs map one to one: lr, n_steps, gamma (``rl.discount``), gae_lambda,
  entropy_coef, value_coef, max_grad_norm; PPO's own: ``rl.ppo_epochs``, ``rl.ppo_minibatches``
  (minibatch size = n_steps · B / ppo_minibatches), ``rl.ppo_clip_range``; advantages normalised
  per minibatch (SB3's default), Adam with SB3's eps 1e-5.

Budget. One A2C update = one rollout of ``n_steps`` decisions in all B slots (n_steps · B
environment steps) and one gradient step. One SB3PPO "update" = one PPO iteration: the same
rollout of n_steps · B environment steps, then ppo_epochs · ppo_minibatches gradient steps.
So ``train(n)`` (``irl.rl_updates_per_iter`` = n inside MEDIRL) takes n · n_steps · B
environment steps with either solver: equal environment steps, more gradient steps for PPO.
The history's ``solver_policy_loss`` / ``solver_value_loss`` / ``solver_entropy`` columns then hold PPO's
clipped surrogate loss, value loss and entropy, means over the call's PPO iterations.

Randomness. SB3 draws actions from torch's global RNG and minibatches from numpy's global RNG,
and seeds both (and Python's) from ``PPO(seed=...)``; that seed is drawn from the run's ``rng``,
so the run's seed fixes everything, and :meth:`SB3PPO.state_dict` carries both global RNG states
so a resumed run continues exactly as an uninterrupted one. Two SB3 solvers interleaved in one
process would share those global RNGs: run one per process (as ``socialnav train`` does).
"""

from __future__ import annotations

import copy
import math
from typing import cast

import numpy as np
import torch
from torch import nn

from socialnav.errors import InputError

try:
    from gymnasium import spaces
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
    from stable_baselines3.common.vec_env import VecEnv
except ImportError as e:   # pragma: no cover - the extra is missing
    raise InputError(f"rl.solver sb3_ppo needs the sb3 extra: pip install -e '.[sb3]' ({e})") from None

from socialnav.config import RlConfig
from socialnav.data.scene import Scene
from socialnav.env.actions import N_ACTIONS
from socialnav.env.replay import EnvParams
from socialnav.features.core import FeatureSet
from socialnav.rl.networks import PolicyNet
from socialnav.rl.slots import EpisodeSlots, RewardFn
from socialnav.rl.solver import SolverStats


class SlotsVecEnv(VecEnv):
    """SB3's VecEnv over :class:`EpisodeSlots`: an ended episode restarts in the same step (SB3's convention).

    Observations are the uint8 feature vectors (``Box(0, 255, (F,), uint8)``: SB3 casts them to
    float). ``outcomes [4]`` counts the ended episodes per Reason since it was last zeroed.
    ``bootstrap_truncation``: report horizon ends as ``TimeLimit.truncated`` so SB3 bootstraps
    them (default False: the horizon is part of the task, as in A2C).
    """

    render_mode = None

    def __init__(self, slots: EpisodeSlots, *, bootstrap_truncation: bool = False) -> None:
        obs_space = spaces.Box(0, 255, (slots.features.dim,), np.uint8)
        super().__init__(slots.batch, obs_space, spaces.Discrete(N_ACTIONS))
        self.slots = slots
        self.bootstrap_truncation = bootstrap_truncation
        self.outcomes = np.zeros(4, np.int64)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        return self.slots.restart()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, np.int64).reshape(self.num_envs)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        assert self._actions is not None, "step_wait before step_async"
        out = self.slots.step(self._actions)
        ended = np.flatnonzero(out.ended)
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        for i in ended:   # the few slots that ended this step
            infos[i] = {"terminal_observation": out.features[i], "reason": int(out.reason[i]),
                        "TimeLimit.truncated": bool(out.truncated[i]) and self.bootstrap_truncation}
        self.outcomes += np.bincount(out.reason[ended], minlength=4)
        self.slots.restart_slots(ended)
        return self.slots.phi.copy(), out.reward, out.ended, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices=None) -> list:
        return [getattr(self, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        return [getattr(self, method_name)(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


class _SharedLayer(BaseFeaturesExtractor):
    """The PolicyNet's shared F → hidden ELU layer as SB3's features extractor (the module itself)."""

    def __init__(self, observation_space: spaces.Space, net: PolicyNet) -> None:
        super().__init__(observation_space, features_dim=net.hidden)
        self.shared = net.shared

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.shared(observations)


class PolicyNetPolicy(ActorCriticPolicy):
    """SB3 actor-critic made of a :class:`PolicyNet`'s modules (``policy_kwargs={"net": policy_net}``).

    features extractor = ``net.shared``, no further MLP layers, ``action_net`` = ``net.action_head``
    (logits of the 35-way categorical), ``value_net`` = ``net.value_head``; no orthogonal re-init:
    training starts from the PolicyNet's own weights, like A2C.
    """

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space, lr_schedule, *,
                 net: PolicyNet, **kwargs) -> None:
        kwargs.update(net_arch=[], activation_fn=nn.ELU, ortho_init=False, features_extractor_class=_SharedLayer,
                      features_extractor_kwargs={"net": net}, share_features_extractor=True)
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build(self, lr_schedule) -> None:
        super()._build(lr_schedule)
        net = self.features_extractor_kwargs["net"]
        self.action_net, self.value_net = net.action_head, net.value_head
        # The optimiser again, over the PolicyNet's parameters (super() built it for the discarded heads).
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)


class _PPO(PPO):
    """SB3's PPO, keeping each optimisation phase's mean losses (policy, value, entropy) in ``losses``."""

    losses: list[tuple[float, float, float]]

    def train(self) -> None:
        super().train()
        v = self.logger.name_to_value
        self.losses.append((float(v["train/policy_gradient_loss"]), float(v["train/value_loss"]),
                            -float(v["train/entropy_loss"])))


def _numpy_global_state() -> dict:
    # legacy=True (the default) gives the MT19937 tuple; numpy's stub also allows the dict form.
    state = cast("tuple[str, np.ndarray, int, int, float]", np.random.get_state())
    name, keys, pos, has_gauss, cached = state
    return {"keys": torch.from_numpy(keys.astype(np.int64)), "pos": int(pos), "has_gauss": int(has_gauss),
            "cached_gaussian": float(cached)}


def _set_numpy_global_state(sd: dict) -> None:
    np.random.set_state(("MT19937", sd["keys"].numpy().astype(np.uint32), int(sd["pos"]), int(sd["has_gauss"]),
                         float(sd["cached_gaussian"])))


class SB3PPO:
    """SB3 PPO over B lock-step slots of one scene, training ``policy`` in place (module docstring).

    Arguments as :class:`socialnav.rl.a2c.A2C`'s; ``rng`` gives SB3's seed (one draw, at construction).
    """

    def __init__(self, scene: Scene, cols: np.ndarray, params: EnvParams, features: FeatureSet, policy: PolicyNet,
                 cfg: RlConfig, reward_fn: RewardFn, rng: np.random.Generator, *, batch: int | None = None,
                 order: np.ndarray | None = None, device: str | torch.device = "cpu") -> None:
        self.features, self.policy, self.cfg = features, policy, cfg
        self.gamma = cfg.discount(params.dt * params.control_every)
        self.slots = EpisodeSlots(scene, cols, params, features, reward_fn, self.gamma, batch=batch, order=order)
        self.batch = self.slots.batch
        self.venv = SlotsVecEnv(self.slots)
        samples = cfg.n_steps * self.batch
        if samples < 2:
            raise InputError(f"rl.solver sb3_ppo needs rl.n_steps x slots >= 2 samples per rollout, got {samples}")
        self.model = _PPO(
            PolicyNetPolicy, self.venv, learning_rate=cfg.lr, n_steps=cfg.n_steps,
            batch_size=max(2, math.ceil(samples / cfg.ppo_minibatches)), n_epochs=cfg.ppo_epochs, gamma=self.gamma,
            gae_lambda=cfg.gae_lambda, clip_range=cfg.ppo_clip_range, ent_coef=cfg.entropy_coef,
            vf_coef=cfg.value_coef, max_grad_norm=cfg.max_grad_norm, policy_kwargs={"net": policy},
            seed=int(rng.integers(2**31 - 1)), device=device, verbose=0)
        self.model.losses = []
        self.model.set_logger(Logger(folder=None, output_formats=[]))   # no output files, no temporary folder
        # Start the slots now, like A2C (SB3 would reset at its first learn() otherwise).
        self.model._last_obs = self.venv.reset()
        self.model._last_episode_starts = np.ones(self.batch, bool)

    def train(self, n_updates: int) -> SolverStats:
        """``n_updates`` PPO iterations (n_updates · n_steps · B environment steps); mean losses, ended episodes."""
        self.model.losses = []
        self.venv.outcomes[:] = 0
        if n_updates > 0:
            # log_interval=None: no logging; SB3 tests for None though it annotates int.
            self.model.learn(total_timesteps=n_updates * self.cfg.n_steps * self.batch, reset_num_timesteps=False,
                             log_interval=None)   # type: ignore[arg-type]  # SB3's annotation is int
        mean = np.mean(self.model.losses, axis=0) if self.model.losses else np.full(3, np.nan)
        out = self.venv.outcomes
        return SolverStats(policy_loss=float(mean[0]), value_loss=float(mean[1]), entropy=float(mean[2]),
                        episodes=int(out[1:].sum()), goals=int(out[1]), collisions=int(out[2]), timeouts=int(out[3]))

    # ------------------------------------------------------------------ checkpoint
    def state_dict(self) -> dict:
        """Optimiser, slots (queue, in-flight episodes), SB3's counters and the global RNG states SB3 draws from.

        Resuming restores all of it, so a resumed run continues exactly (SB3's rollout buffer is
        refilled at every update and need not be saved). Tensors and numbers only (weights_only).
        """
        return {
            "optimizer": copy.deepcopy(self.model.policy.optimizer.state_dict()),
            **self.slots.state_dict(),
            "num_timesteps": int(self.model.num_timesteps),
            "episode_starts": torch.from_numpy(np.asarray(self.model._last_episode_starts, bool).copy()),
            "global_rng": {"torch": torch.get_rng_state(), "numpy": _numpy_global_state()},
        }

    def load_state_dict(self, sd: dict) -> None:
        self.model.policy.optimizer.load_state_dict(sd["optimizer"])
        self.slots.load_state_dict(sd)
        self.model._last_obs = self.slots.phi.copy()
        self.model._last_episode_starts = sd["episode_starts"].numpy().astype(bool)
        self.model.num_timesteps = int(sd["num_timesteps"])
        torch.set_rng_state(sd["global_rng"]["torch"])
        _set_numpy_global_state(sd["global_rng"]["numpy"])
