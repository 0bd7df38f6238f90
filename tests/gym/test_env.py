"""The Gymnasium adapter: Gymnasium's own checker, the vector-env contract (shapes, dtypes, autoreset),
outcomes by known answers, the reward options, and step-for-step agreement with our A2C's slots."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import torch

gymnasium = pytest.importorskip("gymnasium", reason="the gym extra is not installed (pip install -e '.[gym]')")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.utils.passive_env_checker import data_shares_objects  # noqa: E402
from gymnasium.vector import AutoresetMode  # noqa: E402

from socialnav.artifacts import RunFolder, ScenesFolder  # noqa: E402
from socialnav.config import IrlConfig, Params  # noqa: E402
from socialnav.env.replay import EnvParams, Reason  # noqa: E402
from socialnav.errors import InputError  # noqa: E402
from socialnav.features.core import make_feature_set  # noqa: E402
from socialnav.gym import ENV_ID  # noqa: E402
from socialnav.gym.env import ReplayEnv, ReplayVectorEnv  # noqa: E402
from socialnav.irl.medirl import Medirl, train  # noqa: E402
from socialnav.rl.a2c import A2C  # noqa: E402
from socialnav.rl.checkpoint import load_policy  # noqa: E402
from socialnav.rl.networks import PolicyNet  # noqa: E402
from socialnav.rl.rewards import handcrafted_reward, learned_reward  # noqa: E402
from socialnav.rl.slots import EpisodeSlots  # noqa: E402
from socialnav.selection.rules import choose  # noqa: E402
from tests.support import summary_json  # noqa: E402

KEEP, BRAKE = 17, 3          # keep course and speed; keep course, speed −0.225 m/s
MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP]


@pytest.mark.parametrize("feature_set", ["risk", "sam_gc"])
def test_gymnasium_checker_passes_on_the_single_env_view(tiny, feature_set):
    env = gymnasium.make(ENV_ID, scene=tiny.scene, feature_set=feature_set, max_peds=4)
    expected = gymnasium.spaces.MultiBinary if feature_set == "risk" else gymnasium.spaces.Box
    assert isinstance(env.observation_space, expected) and env.action_space == gymnasium.spaces.Discrete(35)
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # the checker reports through warnings: none may be raised
        check_env(env.unwrapped, skip_render_check=True)


def test_single_env_walks_the_queue_and_restarts_it_with_a_seed(outcomes_scene):
    env = ReplayEnv(scene=outcomes_scene, cols=[4, 1, 2])
    cols = [env.reset(seed=0)[1]["col"], env.reset()[1]["col"], env.reset()[1]["col"], env.reset()[1]["col"]]
    assert cols == [4, 1, 2, 4]
    assert env.reset(seed=5)[1]["col"] == 4
    obs, info = env.reset(options={"col": 3})
    assert info == {"reason": Reason.RUNNING, "col": 3, "ped_id": 4}
    assert env.reset()[1]["col"] == 1                    # an explicit column does not move the queue


def test_make_vec_uses_the_vector_entry_point(outcomes_scene, tmp_path):
    ScenesFolder(tmp_path).save(outcomes_scene)              # a scene by name, from a scenes folder
    envs = gymnasium.make_vec(ENV_ID, num_envs=4, scene="synthetic", scenes_dir=tmp_path, feature_set="vasquez_f3_gc")
    assert isinstance(envs, ReplayVectorEnv) and envs.num_envs == 4
    assert envs.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert envs.single_observation_space == gymnasium.spaces.Box(0, 5, (21,), np.uint8)
    assert envs.observation_space.shape == (4, 21) and envs.action_space == gymnasium.spaces.MultiDiscrete([35] * 4)
    same = gymnasium.make_vec("socialnav.gym:" + ENV_ID, num_envs=2, scene=outcomes_scene,
                              autoreset_mode=AutoresetMode.SAME_STEP)
    assert same.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP


def _rollout(envs, seed: int, steps: int) -> list[tuple]:
    """``(actions, obs, reward, terminated, truncated, info)`` of ``steps`` random steps after ``reset(seed)``."""
    obs, info = envs.reset(seed=seed)
    envs.action_space.seed(seed)
    out = [(None, obs, None, None, None, info)]
    for _ in range(steps):
        a = envs.action_space.sample()
        out.append((a, *envs.step(a)))
    return out


@pytest.mark.parametrize("mode", MODES)
def test_vector_env_contract_shapes_dtypes_and_autoreset(tiny, mode):
    envs = gymnasium.make_vec(ENV_ID, num_envs=4, scene=tiny.scene, max_peds=6, autoreset_mode=mode)
    n, single = envs.num_envs, envs.single_observation_space
    steps = _rollout(envs, seed=3, steps=40)
    ended_before = np.zeros(n, bool)
    n_ended = 0
    for k, (_, obs, reward, terminated, truncated, info) in enumerate(steps):
        assert obs in envs.observation_space and obs.shape == (n, 66) and obs.dtype == single.dtype
        assert info["reason"].shape == (n,) and info["reason"].dtype == np.int8 and info["_reason"].all()
        assert info["col"].shape == (n,) and set(info["col"]) <= set(range(6))
        if k > 0:
            assert not data_shares_objects(obs, steps[k - 1][1]) and not data_shares_objects(info, steps[k - 1][5])
        if k == 0:
            continue
        assert reward.shape == (n,) and reward.dtype == np.float64 and np.isfinite(reward).all()
        assert terminated.shape == truncated.shape == (n,) and terminated.dtype == truncated.dtype == np.bool_
        ended = terminated | truncated
        assert not (terminated & truncated).any()
        if mode == AutoresetMode.NEXT_STEP:
            # The step after an episode ends is that slot's reset: no reward, no flag, a fresh episode.
            assert (reward[ended_before] == 0).all() and not ended[ended_before].any()
            assert (info["reason"][ended_before] == Reason.RUNNING).all()
            assert set(info["reason"][ended]) <= {Reason.GOAL, Reason.COLLISION, Reason.TIMEOUT}
            assert not ended_before[np.flatnonzero(ended)].any()
        else:
            assert (info["reason"] == Reason.RUNNING).all()          # every slot runs an episode after the step
            if ended.any():
                np.testing.assert_array_equal(info["_final_obs"], ended)
                np.testing.assert_array_equal(info["_final_info"], ended)
                reasons = info["final_info"]["reason"][ended]
                np.testing.assert_array_equal(terminated[ended], reasons != Reason.TIMEOUT)
                assert all(info["final_obs"][i] in single for i in np.flatnonzero(ended))
                assert all(info["final_obs"][i] is None for i in np.flatnonzero(~ended))
            else:
                assert "final_obs" not in info
        ended_before = ended
        n_ended += int(ended.sum())
    assert n_ended >= 4                                  # collisions within 40 random decisions, and restarts
    again = _rollout(envs, seed=3, steps=40)             # same seed, same actions: the same transitions
    for a, b in zip(steps, again):
        for x, y in zip(a[1:5], b[1:5]):
            np.testing.assert_array_equal(x, y)


def test_same_step_final_obs_is_the_next_step_last_obs(tiny):
    kw = dict(num_envs=4, scene=tiny.scene, max_peds=6)
    nxt = gymnasium.make_vec(ENV_ID, autoreset_mode=AutoresetMode.NEXT_STEP, **kw)
    same = gymnasium.make_vec(ENV_ID, autoreset_mode=AutoresetMode.SAME_STEP, **kw)
    for envs in (nxt, same):
        envs.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(40):
        a = rng.integers(0, 35, 4)
        o1, r1, te1, tr1, i1 = nxt.step(a)
        o2, r2, te2, tr2, i2 = same.step(a)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(te1 | tr1, te2 | tr2)
        ended = np.flatnonzero(te1 | tr1)
        if ended.size:
            for i in ended:
                np.testing.assert_array_equal(i2["final_obs"][i], o1[i])
            np.testing.assert_array_equal(i2["final_info"]["reason"][ended], i1["reason"][ended])
            np.testing.assert_array_equal(i2["final_info"]["col"][ended], i1["col"][ended])
            return                                       # afterwards NEXT_STEP spends a step on the reset
    pytest.fail("no episode ended in 40 decisions")


def test_terminated_vs_truncated_known_outcomes(outcomes_scene):
    envs = ReplayVectorEnv(scene=outcomes_scene)
    envs.reset(seed=0)
    actions = np.array([KEEP, KEEP, KEEP, KEEP, BRAKE, BRAKE])
    first: dict[int, tuple] = {}
    for _ in range(14):
        _, _, terminated, truncated, info = envs.step(actions)
        for i in np.flatnonzero(terminated | truncated):
            first.setdefault(int(i), (bool(terminated[i]), bool(truncated[i]), Reason(int(info["reason"][i]))))
    goal, collision = (True, False, Reason.GOAL), (True, False, Reason.COLLISION)
    timeout = (False, True, Reason.TIMEOUT)
    assert first == {0: goal, 1: goal, 2: collision, 3: collision, 4: timeout, 5: timeout}


def test_handcrafted_reward_known_answers_and_reward_none(outcomes_scene):
    # Decisions of 0.4 s at 1.2 m/s: 0.48 m of progress each; the goal is reached at frame 69 (decision 7)
    # of D = ceil(113 / 10) = 12, so the absorbing tail pays goal_reward * (1 - γ^5) / (1 - γ).
    envs = ReplayVectorEnv(scene=outcomes_scene, cols=[0], gamma=0.5)
    envs.reset()
    rewards = [envs.step(np.array([KEEP]))[1][0] for _ in range(7)]
    np.testing.assert_allclose(rewards, [0.48] * 6 + [(1 - 0.5 ** 5) / 0.5], rtol=1e-5)
    plain = ReplayVectorEnv(scene=outcomes_scene, cols=[0], gamma=0.0)
    plain.reset()
    assert [plain.step(np.array([KEEP]))[1][0] for _ in range(7)][-1] == pytest.approx(1.0)
    silent = ReplayVectorEnv(scene=outcomes_scene, reward="none")
    silent.reset()
    for _ in range(14):
        assert not silent.step(np.full(6, KEEP))[1].any()


def test_slots_step_exactly_like_a2c(outcomes_scene):
    """A2C driven by a policy that always keeps course, against the SAME_STEP vector env: same MDP, step for step."""
    params = Params.model_validate({"rl": {"n_steps": 30, "hidden": 8}})
    env = EnvParams.from_config(params.env, outcomes_scene.fps)
    fs = make_feature_set("risk", params.features, env)
    policy = PolicyNet(fs.dim, 8)
    with torch.no_grad():
        for p in policy.parameters():
            p.zero_()
        policy.action_head.bias[KEEP] = 1000.0           # softmax is one-hot: A2C samples KEEP every time
    cols = np.array([2, 0, 3, 1, 4])
    a2c = A2C(outcomes_scene, cols, env, fs, policy, params.rl, handcrafted_reward(params.rl),
              np.random.default_rng(0), batch=4)
    a2c._rollout()
    envs = ReplayVectorEnv(4, scene=outcomes_scene, cols=cols, params=params, autoreset_mode="SameStep")
    obs, _ = envs.reset()
    for i in range(params.rl.n_steps):
        np.testing.assert_array_equal(obs, a2c.obs[i])
        obs, reward, terminated, truncated, _ = envs.step(np.full(4, KEEP))
        np.testing.assert_array_equal(reward.astype(np.float32), a2c.rewards[i].numpy())
        np.testing.assert_array_equal(terminated | truncated, a2c.dones[i].numpy() > 0)
    assert envs.slots.queue == a2c.queue and a2c.dones.sum() > 4    # several restarts from the queue
    np.testing.assert_array_equal(envs.slots.state.col, a2c.state.col)


def test_shuffled_queue_order_comes_from_the_seed(outcomes_scene):
    envs = ReplayVectorEnv(3, scene=outcomes_scene, shuffle=True)
    orders = {s: tuple(envs.reset(seed=s)[1]["col"]) for s in range(8)}
    assert orders[3] == tuple(envs.reset(seed=3)[1]["col"])
    assert len(set(orders.values())) > 1
    assert tuple(ReplayVectorEnv(3, scene=outcomes_scene).reset(seed=3)[1]["col"]) == (0, 1, 2)


def test_learned_reward_from_a_run_folder(tiny, tmp_path):
    irl = IrlConfig(iterations=1, rl_updates_per_iter=1, reward_hidden=16)
    rl = Params.model_validate({"rl": {"hidden": 16, "n_steps": 2}}).rl
    for method, learn in (("irl_risk", True), ("rl_risk", False)):
        trainer = Medirl(tiny.scene, tiny.expert, tiny.env, tiny.features, irl, rl, learn_reward=learn,
                         rng=np.random.default_rng(0), generator=torch.Generator().manual_seed(0))
        train(trainer, 1, RunFolder(tmp_path / method), method=method, seed=0, fingerprint="f")
        RunFolder(tmp_path / method).write_summary(summary_json(method, 0, 1, "f"))
    run = RunFolder(tmp_path / "irl_risk")
    _, net, _ = load_policy(run.checkpoint(choose(run, "svf_diff").iteration))
    envs = ReplayVectorEnv(scene=tiny.scene, cols=tiny.expert.cols, reward="learned", reward_from=run.path)
    slots = EpisodeSlots(tiny.scene, tiny.expert.cols, tiny.env, tiny.features, learned_reward(net), envs.slots.gamma)
    envs.reset()
    slots.restart()
    rng = np.random.default_rng(1)
    for _ in range(5):
        a = rng.integers(0, 35, tiny.expert.cols.size)
        np.testing.assert_array_equal(envs.step(a)[1], slots.step(a).reward.astype(np.float64))
    ReplayVectorEnv(scene=tiny.scene, reward="learned", reward_from=run.checkpoint(1))   # a checkpoint file too
    with pytest.raises(InputError, match="no learned reward"):
        ReplayVectorEnv(scene=tiny.scene, reward="learned", reward_from=tmp_path / "rl_risk")
    with pytest.raises(InputError, match="feature set 'risk'"):
        ReplayVectorEnv(scene=tiny.scene, feature_set="sam_gc", reward="learned", reward_from=run.path)
    with pytest.raises(InputError, match="needs reward_from"):
        ReplayVectorEnv(scene=tiny.scene, reward="learned")
    with pytest.raises(InputError, match="unknown reward"):
        ReplayVectorEnv(scene=tiny.scene, reward="bonus")
