"""Gymnasium views of the lock-step replay environment: :class:`ReplayVectorEnv` and :class:`ReplayEnv`.

Both run :class:`socialnav.rl.slots.EpisodeSlots`, the environment side of our A2C, so a Gymnasium
learner sees exactly the MDP our solver trains on:

- one sub-environment per pedestrian slot; slot i starts with the i-th training pedestrian and an
  ended episode restarts with the next pedestrian of a cyclic queue (A2C's queue; ``shuffle=True``
  draws the cycle's order from the seed of ``reset``);
- one step = one decision: the action is held for ``env.control_every`` frames
  (:func:`~socialnav.env.replay.step_decision`), contacts and the goal checked every frame;
- observation: the feature vector of a registered feature set (``MultiBinary(F)`` for the one-hot
  sets risk, risk_ext, vasquez_f1_gc; ``Box(0, count_cap, (F,), uint8)`` for the sets with
  capped counts, sam_gc and vasquez_f3_gc); action: ``Discrete(35)`` (docs/method.md §2's table);
- reward (``reward=``): ``"handcrafted"`` (the RL baseline's: ``rl.goal_reward``,
  ``rl.collision_reward``, ``rl.progress_reward`` per metre of progress), ``"learned"`` (a trained
  MEDIRL reward net R_θ(φ(s)), from ``reward_from``: a run folder, whose best-SVF checkpoint is
  used, or a checkpoint file), ``"none"`` (0: for imitation libraries that bring their own), or a
  :data:`~socialnav.rl.slots.RewardFn`. As in A2C the reward of a terminal state includes its
  absorbing tail up to H_p in closed form, discounted by ``gamma`` (default ``rl.discount`` of
  the decision interval; ``gamma=0`` gives the plain per-step reward);
- ``terminated``: goal reached or collision (when ``env.terminate_on_collision``); ``truncated``:
  the pedestrian's horizon H_p; ``info["reason"]`` is the :class:`~socialnav.env.replay.Reason`
  (an int8 array ``[num_envs]`` in the vector env, 0 = RUNNING), ``info["col"]`` the pedestrian
  column of the episode.

Autoreset (``autoreset_mode``, also ``metadata["autoreset_mode"]``): ``NEXT_STEP`` (Gymnasium's
default: the step after an episode ends resets that slot, ignores its action and returns reward 0,
neither flag, the new episode's first observation) or ``SAME_STEP`` (the slot restarts in the
step where its episode ends; the returned observation is the new episode's first,
``info["final_obs"]`` / ``info["final_info"]`` (masked by ``_final_obs`` / ``_final_info``) hold
the ended episode's last observation and its reason and column). ``DISABLED`` is not offered.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from socialnav.artifacts import RunFolder, ScenesFolder
from socialnav.config import Params, load_params
from socialnav.data.scene import Scene
from socialnav.env.actions import N_ACTIONS
from socialnav.env.replay import EnvParams, Reason
from socialnav.errors import InputError
from socialnav.features.core import FeatureSet, make_feature_set
from socialnav.rl.networks import RewardNet
from socialnav.rl.rewards import handcrafted_reward, learned_reward
from socialnav.rl.slots import EpisodeSlots, RewardFn

REWARDS = ("handcrafted", "learned", "none")
COUNT_BLOCKS = frozenset({"sam_sectors", "sam_total", "force_counts"})   # blocks holding counts up to count_cap


def observation_space(features: FeatureSet, count_cap: int) -> spaces.Space:
    """``MultiBinary(F)`` when every block of the set is 0/1, else ``Box(0, count_cap, (F,), uint8)``."""
    if any(name in COUNT_BLOCKS for name, _ in features.blocks):
        return spaces.Box(0, count_cap, (features.dim,), np.uint8)
    return spaces.MultiBinary(features.dim)


def load_reward_net(path: str | Path, feature_set: str, select_by: str = "svf_diff") -> RewardNet:
    """The reward net of a run folder's checkpoint chosen by ``select_by`` (``train.select_by``), or of a checkpoint
    file, for ``feature_set``."""
    from socialnav.rl.checkpoint import load_policy
    from socialnav.selection.rules import choose

    path = Path(path)
    checkpoint = RunFolder(path).checkpoint(choose(RunFolder(path), select_by).iteration) if path.is_dir() else path
    _, reward, meta = load_policy(checkpoint)
    if reward is None:
        raise InputError(f"{checkpoint}: this checkpoint has no learned reward (rl_risk, bc_*, gail_*; train an "
                         "irl_* method or airl_risk)")
    if meta["feature_set"] != feature_set:
        raise InputError(f"{checkpoint}: reward net of feature set {meta['feature_set']!r}, the environment "
                         f"observes {feature_set!r}")
    return reward


@dataclass(frozen=True)
class ReplaySetup:
    """What both views are built from (:func:`replay_setup`)."""

    scene: Scene
    env: EnvParams
    features: FeatureSet
    cols: np.ndarray
    reward_fn: RewardFn | None
    gamma: float
    observation_space: spaces.Space


def replay_setup(scene: Scene | str, feature_set: str = "risk", *, params: Params | str | Path | None = None,
                 cols: Sequence[int] | np.ndarray | None = None, max_peds: int | None = None,
                 reward: str | RewardFn = "handcrafted", reward_from: str | Path | None = None,
                 gamma: float | None = None, scenes_dir: str | Path = "data/scenes") -> ReplaySetup:
    """Resolve the constructor arguments of :class:`ReplayVectorEnv` / :class:`ReplayEnv`.

    ``scene``: a Scene or the name of a parsed scene in ``scenes_dir``. ``params``: a Params, a
    params.yaml path, or None (the defaults); its env, features and rl sections are used.
    ``cols``: the training pedestrian columns (default: every pedestrian, or the first ``max_peds``).
    """
    if params is None:
        params = Params()
    elif not isinstance(params, Params):
        params = load_params(params)
    if isinstance(scene, str):
        scene = ScenesFolder(Path(scenes_dir), fps=params.data.fps).load(scene)
    env = EnvParams.from_config(params.env, scene.fps)
    features = make_feature_set(feature_set, params.features, env)
    ped_cols = np.arange(scene.n_peds, dtype=np.int64) if cols is None else np.asarray(cols, np.int64)
    if max_peds is not None:
        ped_cols = ped_cols[:max_peds]
    if ped_cols.ndim != 1 or ped_cols.size == 0 or ped_cols.min() < 0 or ped_cols.max() >= scene.n_peds:
        raise InputError(f"cols: expected pedestrian columns in [0, {scene.n_peds}) of scene {scene.name}")
    if callable(reward):
        reward_fn = reward
    elif reward == "handcrafted":
        reward_fn = handcrafted_reward(params.rl)
    elif reward == "learned":
        if reward_from is None:
            raise InputError("reward 'learned' needs reward_from: a run folder or a checkpoint of a method that "
                             "learns a reward (irl_*, airl_risk)")
        reward_fn = learned_reward(load_reward_net(reward_from, feature_set, params.train.select_by))
    elif reward == "none":
        reward_fn = None
    else:
        raise InputError(f"unknown reward {reward!r}; expected one of {list(REWARDS)} or a reward function")
    gamma = params.rl.discount(env.dt * env.control_every) if gamma is None else float(gamma)
    return ReplaySetup(scene=scene, env=env, features=features, cols=ped_cols, reward_fn=reward_fn, gamma=gamma,
                       observation_space=observation_space(features, params.features.count_cap))


def _info(reason: np.ndarray, col: np.ndarray, mask: np.ndarray) -> dict[str, Any]:   # arrays; step adds more
    return {"reason": reason.astype(np.int8), "_reason": mask.copy(), "col": col.astype(np.int64),
            "_col": mask.copy()}


class ReplayVectorEnv(VectorEnv):
    """``num_envs`` lock-step pedestrian slots as one Gymnasium vector environment (module docstring).

    Args:
        num_envs: slots (default: one per training pedestrian).
        scene, feature_set, params, cols, max_peds, reward, reward_from, gamma, scenes_dir:
            see :func:`replay_setup` and the module docstring.
        shuffle: each ``reset`` draws the queue's cycle order from ``np_random`` (default: the
            columns in order, like A2C; with it ``reset(seed=s)`` fixes the order).
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (default) or ``SAME_STEP`` (or their values).
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int | None = None, *, scene: Scene | str, feature_set: str = "risk",
                 params: Params | str | Path | None = None, cols: Sequence[int] | np.ndarray | None = None,
                 max_peds: int | None = None, reward: str | RewardFn = "handcrafted",
                 reward_from: str | Path | None = None, gamma: float | None = None, shuffle: bool = False,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 scenes_dir: str | Path = "data/scenes") -> None:
        mode = AutoresetMode(autoreset_mode)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode {mode}: expected NEXT_STEP or SAME_STEP")
        self.setup = replay_setup(scene, feature_set, params=params, cols=cols, max_peds=max_peds, reward=reward,
                                  reward_from=reward_from, gamma=gamma, scenes_dir=scenes_dir)
        s = self.setup
        self.slots = EpisodeSlots(s.scene, s.cols, s.env, s.features, s.reward_fn, s.gamma, batch=num_envs)
        self.num_envs = self.slots.batch
        self.shuffle = shuffle
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.single_observation_space = s.observation_space
        self.single_action_space = spaces.Discrete(N_ACTIONS)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._dtype = self.single_observation_space.dtype
        self._autoreset = np.zeros(self.num_envs, bool)   # NEXT_STEP: slots whose episode ended last step

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Every slot afresh from the head of the queue: ``(obs [num_envs, F], info)``."""
        super().reset(seed=seed)
        order = self.np_random.permutation(self.slots.cols) if self.shuffle else None
        phi = self.slots.restart(order)
        self._autoreset[:] = False
        state = self.slots.state
        assert state is not None   # restarted above
        return phi.astype(self._dtype), _info(state.reason, state.col, np.ones(self.num_envs, bool))

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One decision of every slot: ``(obs, rewards, terminations, truncations, info)``, arrays ``[num_envs]``."""
        out = self.slots.step(np.asarray(actions))
        everyone = np.ones(self.num_envs, bool)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            # The slots that ended last step were absorbed by this step (reward 0, no flag): restart them now.
            pending = np.flatnonzero(self._autoreset)
            self.slots.restart_slots(pending)
            self._autoreset = out.ended
            assert self.slots.state is not None   # set by the step
            info = _info(out.reason, self.slots.state.col, everyone)
        else:
            ended = np.flatnonzero(out.ended)
            info = _info(np.zeros(self.num_envs, np.int8), out.col, everyone)
            if ended.size:
                final_obs = np.full(self.num_envs, None, dtype=object)
                for i in ended:   # the few slots that ended this step
                    final_obs[i] = out.features[i].astype(self._dtype)
                self.slots.restart_slots(ended)
                info.update(final_obs=final_obs, _final_obs=out.ended.copy(),
                            final_info=_info(out.reason, out.col, out.ended), _final_info=out.ended.copy())
                assert self.slots.state is not None   # set by the step
                info["col"] = self.slots.state.col.copy()
        return (self.slots.phi.astype(self._dtype), out.reward.astype(np.float64), out.terminated, out.truncated,
                info)


class ReplayEnv(gymnasium.Env):
    """A single-episode view: one slot of :class:`ReplayVectorEnv`, for ``gymnasium.make`` and Gymnasium's checker.

    ``reset()`` starts the next pedestrian of the queue; ``reset(seed=s)`` restarts the queue from its
    head (with ``shuffle``: in an order drawn from ``s``); ``reset(options={"col": c})`` starts
    pedestrian column ``c`` without moving the queue. ``info``: ``reason`` (a
    :class:`~socialnav.env.replay.Reason`), ``col`` and ``ped_id`` of the episode.
    Arguments as :class:`ReplayVectorEnv`'s.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, *, scene: Scene | str, feature_set: str = "risk", params: Params | str | Path | None = None,
                 cols: Sequence[int] | np.ndarray | None = None, max_peds: int | None = None,
                 reward: str | RewardFn = "handcrafted", reward_from: str | Path | None = None,
                 gamma: float | None = None, shuffle: bool = False, scenes_dir: str | Path = "data/scenes") -> None:
        self.setup = replay_setup(scene, feature_set, params=params, cols=cols, max_peds=max_peds, reward=reward,
                                  reward_from=reward_from, gamma=gamma, scenes_dir=scenes_dir)
        s = self.setup
        self.slots = EpisodeSlots(s.scene, s.cols, s.env, s.features, s.reward_fn, s.gamma, batch=1)
        self.shuffle = shuffle
        self.observation_space = s.observation_space
        self.action_space = spaces.Discrete(N_ACTIONS)
        self._dtype = self.observation_space.dtype

    def _episode_info(self, reason: int, col: int) -> dict[str, Any]:
        return {"reason": Reason(int(reason)), "col": int(col), "ped_id": int(self.setup.scene.ped_ids[col])}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        col = None if not options or options.get("col") is None else int(options["col"])
        fresh_queue = seed is not None or self.slots.state is None
        if fresh_queue:
            phi = self.slots.restart(self.np_random.permutation(self.slots.cols) if self.shuffle else None)
        if col is not None:
            phi = self.slots.restart_slots(np.zeros(1, np.int64), np.array([col]))
            if fresh_queue:
                self.slots.queue = 0   # the next reset() starts the head of the queue
        elif not fresh_queue:
            phi = self.slots.restart_slots(np.zeros(1, np.int64))
        assert self.slots.state is not None   # restarted above
        return phi[0].astype(self._dtype), self._episode_info(Reason.RUNNING, self.slots.state.col[0])

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        out = self.slots.step(np.array([action], np.int64))
        return (out.features[0].astype(self._dtype), float(out.reward[0]), bool(out.terminated[0]),
                bool(out.truncated[0]), self._episode_info(out.reason[0], out.col[0]))
