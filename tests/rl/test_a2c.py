"""Batched A2C: absorbing-tail credit, slot restarts, the handcrafted reward, and learning a trivial task."""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import pytest
import torch

from socialnav.config import EnvConfig, FeaturesConfig, RlConfig
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.demos.svf import collect_states
from socialnav.env.replay import EnvParams, EnvState, Reason, reset, step
from socialnav.features.core import make_feature_set, with_terminal_bits
from socialnav.rl.a2c import A2C, greedy_actor, sample_actions
from socialnav.rl.acting import greedy_actions
from socialnav.rl.networks import PolicyNet
from socialnav.rl.rewards import handcrafted_reward
from socialnav.rl.slots import Transition, restart_slots, transition_weight

N_WALKERS = 20


@pytest.fixture(scope="module")
def walkers():
    """20 pedestrians walking 3.6 m straight along +x, 3 m apart in y (nobody within the risk rings)."""
    tracks = [straight_track([0.0, 3.0 * i], [1.2, 0.0], 76) for i in range(N_WALKERS)]
    scene = scene_from_tracks(tracks)
    env = EnvParams.from_config(EnvConfig(), scene.fps, init_motion="rest")
    return scene, env, make_feature_set("risk", FeaturesConfig(), env)


def _state(t, horizon, at_goal=False, collided=False) -> EnvState:
    s, _ = reset(scene_from_tracks([straight_track([0, 0], [1, 0], 10)]), np.array([0]),
                 EnvParams.from_config(EnvConfig(), fps=25.0))
    one = np.array
    return replace(s, t=one([t]), horizon=one([horizon]), at_goal=one([at_goal]), collided=one([collided]),
                   done=one([at_goal or collided or t >= horizon]))


def test_transition_weight_is_the_closed_form_of_the_absorbing_tail():
    gamma = 0.9
    # A terminal state reached at t = 7 of H = 10 is counted m = 3 times: 1 + γ + γ².
    assert transition_weight(_state(7, 10, at_goal=True), gamma)[0] == pytest.approx(1 + 0.9 + 0.81)
    assert transition_weight(_state(7, 10, collided=True), 1.0)[0] == pytest.approx(3.0)
    assert transition_weight(_state(10, 10, at_goal=True), gamma)[0] == 0.0      # reached at the horizon
    assert transition_weight(_state(4, 10), gamma)[0] == 1.0                      # an ordinary step
    assert transition_weight(_state(10, 10), gamma)[0] == 0.0                     # truncation: not counted


def test_restart_slots_resets_only_those_slots(walkers):
    scene, env, fs = walkers
    s, _ = reset(scene, np.arange(6), env)
    for _ in range(5):
        s, _ = step(scene, s, np.full(6, 31), env)         # accelerate straight ahead
    slots, cols = np.array([1, 4]), np.array([10, 11])
    new, fresh_obs = restart_slots(scene, s, slots, cols, env)
    ref, ref_obs = reset(scene, cols, env)
    keep = np.array([0, 2, 3, 5])
    for f in fields(EnvState):
        np.testing.assert_array_equal(getattr(new, f.name)[slots], getattr(ref, f.name), err_msg=f.name)
        np.testing.assert_array_equal(getattr(new, f.name)[keep], getattr(s, f.name)[keep], err_msg=f.name)
    np.testing.assert_array_equal(fs(fresh_obs), fs(ref_obs))


def test_sample_actions_follows_the_probabilities():
    rng = np.random.default_rng(0)
    one_hot = np.eye(35)[[3, 17, 34]]
    np.testing.assert_array_equal(sample_actions(one_hot, rng), [3, 17, 34])
    probs = np.zeros((20000, 35))
    probs[:, [2, 5]] = [0.25, 0.75]
    a = sample_actions(probs, rng)
    assert set(np.unique(a)) == {2, 5}
    assert np.mean(a == 5) == pytest.approx(0.75, abs=0.02)


def test_handcrafted_reward_known_answers(walkers):
    scene, env, fs = walkers
    cfg = RlConfig(goal_reward=1.0, collision_reward=-1.0, progress_reward=0.5)
    prev, _ = reset(scene, np.arange(3), env, speed=np.array([1.0, 1.0, 1.0]))
    new, obs = step(scene, prev, np.full(3, env.actions.keep), env)      # 0.04 m towards the goal
    vec = with_terminal_bits(fs(obs), obs)
    vec[1, -2] = 1                                                  # pretend episode 1 reached its goal
    vec[2, -1] = 1                                                  # and episode 2 collided
    r = handcrafted_reward(cfg)(vec, Transition(prev, new, obs))
    np.testing.assert_allclose(r, [0.5 * 0.04, 1.0, -1.0], atol=1e-6)


def _a2c(walkers, cfg, seed=0):
    scene, env, fs = walkers
    policy = PolicyNet(fs.dim, 64, generator=torch.Generator().manual_seed(seed))
    return A2C(scene, np.arange(N_WALKERS), env, fs, policy, cfg, handcrafted_reward(cfg), np.random.default_rng(seed))


def test_state_dict_round_trip_continues_identically(walkers):
    cfg = RlConfig(n_steps=8, lr=1e-3)
    a = _a2c(walkers, cfg)
    a.train(3)
    sd = {k: v for k, v in a.state_dict().items()}
    policy_sd = {k: v.clone() for k, v in a.policy.state_dict().items()}
    rng_state = a.rng.bit_generator.state
    ref = a.train(3)
    b = _a2c(walkers, cfg, seed=1)                    # different weights, RNG, queue: all overwritten
    b.policy.load_state_dict(policy_sd)
    b.load_state_dict(sd)
    b.rng.bit_generator.state = rng_state
    assert b.train(3) == ref
    for k, v in a.policy.state_dict().items():
        assert torch.equal(v, b.policy.state_dict()[k])
    assert a.queue == b.queue


def test_finished_episodes_restart_from_the_queue(walkers):
    cfg = RlConfig(n_steps=50)
    a = _a2c(walkers, cfg)
    a.train(4)                                       # 200 steps > H = 113: every first episode has ended
    assert a.queue >= 2 * N_WALKERS
    assert not a.state.done.any()
    # Slot restarts take the columns in queue order: the newest episodes are the last queue items.
    assert set(a.state.col) <= set(range(N_WALKERS))


@pytest.mark.slow
def test_a2c_learns_to_walk_to_a_goal_ahead(walkers):
    # The default progress weight (0.001 per metre) is too weak to learn in a few hundred updates from a
    # standing start; with 1.0 per metre and lr 1e-3 the greedy policy reaches every goal within ~100 updates.
    scene, env, fs = walkers
    cfg = RlConfig(lr=1e-3, progress_reward=1.0)
    a = _a2c(walkers, cfg)
    before = collect_states(scene, np.arange(N_WALKERS), env, fs, act=greedy_actor(a.policy))
    stats = a.train(200)
    after = collect_states(scene, np.arange(N_WALKERS), env, fs, act=greedy_actor(a.policy))
    assert np.mean(before.reason == Reason.GOAL) < 0.5
    assert np.mean(after.reason == Reason.GOAL) >= 0.9
    assert stats.episodes > 0 and np.isfinite(stats.policy_loss)


def test_the_loss_on_distinct_rows_has_the_gradients_of_the_loss_on_every_row():
    # A2C's update runs the policy once per distinct feature vector and gathers each row's outputs from it: the
    # gradients must be those of running it on every row (in exact arithmetic the same sums; in floats another
    # order, so equal to float32 rounding).
    from socialnav.features.core import distinct_index

    gen = torch.Generator().manual_seed(3)
    policy = PolicyNet(66, 64, generator=gen)
    base = (torch.rand(40, 66, generator=gen) < 0.3).to(torch.uint8)
    x = base[torch.randint(0, 40, (640,), generator=gen)]          # 640 rows, at most 40 distinct
    target = torch.randn(640, generator=gen)
    actions = torch.randint(0, 35, (640,), generator=gen)

    def loss(logp, value):
        return (logp[torch.arange(640), actions] * target).mean() + ((value - target) ** 2).mean()

    logits, value = policy(x.float())
    loss(torch.log_softmax(logits, -1), value).backward()
    expected = [p.grad.clone() for p in policy.parameters()]
    policy.zero_grad()
    distinct, index = distinct_index(x.numpy())
    assert len(distinct) <= 40 and np.array_equal(distinct[index], x.numpy())
    logits, value = policy(torch.from_numpy(distinct).float())
    rows = torch.from_numpy(index)
    loss(torch.log_softmax(logits, -1)[rows], value[rows]).backward()
    for want, p in zip(expected, policy.parameters()):
        torch.testing.assert_close(p.grad, want, rtol=1e-5, atol=1e-6 * want.abs().max().item())


def test_greedy_rows_are_the_greedy_actions_of_every_row():
    gen = torch.Generator().manual_seed(4)
    policy = PolicyNet(66, 32, generator=gen)
    phi = (np.random.default_rng(0).random((300, 66)) < 0.2).astype(np.uint8)[np.arange(300) % 17]
    np.testing.assert_array_equal(greedy_actions(policy, phi), policy.greedy(torch.from_numpy(phi).float()).numpy())
    assert greedy_actions(policy, phi[:0]).shape == (0,)


def test_sampling_through_an_index_is_sampling_every_row():
    # The rollout samples from the distinct rows' probabilities through each row's index: the same actions as
    # sampling from the gathered [B, A] probabilities, with the same draws.
    rng = np.random.default_rng(11)
    probs = rng.random((7, 35))
    probs /= probs.sum(axis=1, keepdims=True)
    index = rng.integers(0, 7, 500)
    a = sample_actions(probs, np.random.default_rng(3), index)
    b = sample_actions(probs[index], np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)
    u = np.random.default_rng(3).random(500)              # the inverse CDF by hand, row by row
    cdf = np.cumsum(probs[index], axis=1)
    np.testing.assert_array_equal(a, np.minimum((cdf < (u * cdf[:, -1])[:, None]).sum(axis=1), 34))


def test_the_learned_reward_follows_every_change_of_its_net():
    # The reward keeps each distinct state's value while the net's weights are those it was computed with: after
    # an optimiser step, a load or an in-place edit it must give the new net's values, never the kept ones. (A row's
    # float bits may differ with the batch it is computed in, MKL blocking products by rows: equal to rounding.)
    from socialnav.rl.networks import RewardNet
    from socialnav.rl.rewards import learned_reward

    gen = torch.Generator().manual_seed(5)
    net = RewardNet(10, 16, generator=gen)
    torch.nn.init.normal_(net.net[2].weight, generator=gen)       # not the zero start: every state's reward differs
    states = (np.random.default_rng(1).random((200, 10)) < 0.4).astype(np.uint8)[np.arange(200) % 23]
    reward = learned_reward(net)

    def same(got: np.ndarray, want: np.ndarray) -> None:
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)

    def direct() -> np.ndarray:
        with torch.no_grad():
            return net(torch.from_numpy(states).float()).numpy()

    same(reward(states), direct())
    same(reward(states[::-1]), direct()[::-1])        # met again: the kept values
    before = direct()
    opt = torch.optim.SGD(net.parameters(), lr=0.5)
    net(torch.from_numpy(states).float()).sum().backward()
    opt.step()
    same(reward(states), direct())
    net.load_state_dict(RewardNet(10, 16, generator=torch.Generator().manual_seed(6)).state_dict())
    same(reward(states), direct())
    with torch.no_grad():
        net.net[2].bias.add_(1.0)
    same(reward(states), direct())
    assert np.abs(direct() - before).max() > 0.1            # each change moved the rewards well past rounding
