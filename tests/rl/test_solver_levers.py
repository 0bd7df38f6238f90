"""The solver and reward-learning levers of issue 9: control interval credit, discount per second, GAE(λ),
reward optimiser steps, L2, and the reward net's output."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from socialnav.config import EnvConfig, FeaturesConfig, IrlConfig, RlConfig
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.demos.expert import ExpertData
from socialnav.demos.svf import SVF, StateTrajectories, align, collect_states
from socialnav.env.replay import EnvParams, reset
from socialnav.features.core import make_feature_set
from socialnav.irl.medirl import Medirl, reward_loss
from socialnav.rl.a2c import A2C
from socialnav.rl.networks import PolicyNet, RewardNet
from socialnav.rl.rewards import handcrafted_reward
from socialnav.rl.slots import transition_weight


def _state(t, horizon, at_goal=False):
    s, _ = reset(scene_from_tracks([straight_track([0, 0], [1, 0], 10)]), np.array([0]),
                 EnvParams.from_config(EnvConfig(), fps=25.0))
    one = np.array
    return replace(s, t=one([t]), horizon=one([horizon]), at_goal=one([at_goal]), collided=one([False]),
                   done=one([at_goal or t >= horizon]))


def test_transition_weight_counts_decisions():
    g = 0.9
    # H = 113 frames, k = 10: D = 12 decisions. A goal reached at frame 25 is decision 3: m = 9 remain.
    assert transition_weight(_state(25, 113, at_goal=True), g, 10)[0] == pytest.approx((1 - g ** 9) / (1 - g))
    assert transition_weight(_state(110, 113), g, 10)[0] == 1.0        # decision 11 < 12: counted
    assert transition_weight(_state(113, 113), g, 10)[0] == 0.0        # truncated mid-interval: d = 12
    assert transition_weight(_state(120, 120, at_goal=True), g, 10)[0] == 0.0


def test_discount_per_second_keeps_its_meaning_across_control_intervals():
    cfg = RlConfig(horizon_s=8.0)
    assert cfg.discount(0.4) == pytest.approx(0.95)
    assert cfg.discount(0.04) == pytest.approx(0.995)
    assert RlConfig(gamma=0.9).discount(0.4) == 0.9
    with pytest.raises(ValueError, match="rl.gamma or rl.horizon_s, not both"):
        RlConfig(gamma=0.9, horizon_s=8.0)
    assert RlConfig().discount(0.4) == pytest.approx(0.95)          # the default: an 8 s horizon


@pytest.fixture(scope="module")
def walkers():
    tracks = [straight_track([0.0, 3.0 * i], [1.2, 0.0], 76) for i in range(4)]
    scene = scene_from_tracks(tracks)
    env = EnvParams.from_config(EnvConfig(control_every=5), scene.fps)
    return scene, env, make_feature_set("risk", FeaturesConfig(), env)


def _a2c(walkers, cfg):
    scene, env, fs = walkers
    policy = PolicyNet(fs.dim, 16, generator=torch.Generator().manual_seed(0))
    return A2C(scene, np.arange(4), env, fs, policy, cfg, handcrafted_reward(cfg), np.random.default_rng(0))


def test_gae_lambda_known_answers(walkers):
    a = _a2c(walkers, RlConfig(n_steps=3, gamma=0.5, gae_lambda=0.0))
    a.rewards = torch.tensor([[1.0], [2.0], [4.0]])
    a.values = torch.tensor([[10.0], [20.0], [40.0]])
    a.dones = torch.tensor([[0.0], [1.0], [0.0]])
    nxt = torch.tensor([100.0])
    # λ = 0: one-step targets r + γ V' (0 after an episode ends).
    torch.testing.assert_close(a.returns(nxt), torch.tensor([[1 + 0.5 * 20], [2.0], [4 + 0.5 * 100]]))
    # λ = 1 (GAE and the n-step path agree): discounted sums bootstrapped from V.
    expect = torch.tensor([[1 + 0.5 * 2], [2.0], [4 + 0.5 * 100]])
    a.cfg = RlConfig(n_steps=3, gamma=0.5, gae_lambda=1.0)
    torch.testing.assert_close(a.returns(nxt), expect)
    a.cfg = RlConfig(n_steps=3, gamma=0.5, gae_lambda=0.999999)
    torch.testing.assert_close(a.returns(nxt), expect, atol=1e-3, rtol=0)


def test_a2c_rollout_spans_k_frames_per_decision(walkers):
    a = _a2c(walkers, RlConfig(n_steps=2))
    a.update()
    assert (a.state.t == 10).all()                     # 2 decisions x 5 frames, nobody finished yet


def _trainer(walkers, irl: IrlConfig) -> Medirl:
    scene, env, fs = walkers
    cols = np.arange(4)
    tr = collect_states(scene, cols, env, fs)
    ex = ExpertData(scene=scene.name, feature_set="risk", dim=fs.dim, ped_ids=scene.ped_ids[cols], cols=cols,
                    trajectories=tr, svf=tr.svf())
    return Medirl(scene, ex, env, fs, irl, RlConfig(hidden=16), learn_reward=True, rng=np.random.default_rng(0),
                  generator=torch.Generator().manual_seed(0))


def test_l2_alone_shrinks_the_weights_by_the_sgd_factor(walkers):
    # When the agent's SVF equals the expert's, Eq. 3's loss is 0 and only the L2 term acts:
    # each step multiplies every weight matrix by (1 − 2·lr·l2); biases are not penalised.
    lr, l2, steps = 0.1, 0.5, 3
    m = _trainer(walkers, IrlConfig(reward_hidden=8, reward_lr=lr, reward_l2=l2, reward_steps=steps))
    before = {k: v.clone() for k, v in m.reward_net.state_dict().items()}
    m.reward_update(*align(m.expert.svf, m.expert.svf))
    after = m.reward_net.state_dict()
    for k in before:
        factor = (1 - 2 * lr * l2) ** steps if k.endswith("weight") else 1.0
        torch.testing.assert_close(after[k], before[k] * factor)


def test_reward_steps_and_adam_lower_the_loss_of_eq3(walkers):
    m = _trainer(walkers, IrlConfig(reward_hidden=8, reward_optimizer="adam", reward_lr=0.01, reward_steps=4))
    tr = m.expert.trajectories
    # An agent that stands in one non-expert state for the whole horizon.
    fake = np.zeros_like(tr.states[:1])
    agent = StateTrajectories(states=fake, weights=np.array([float(tr.horizon.sum())]), episode=np.zeros(1, int),
                              t=np.zeros(1, int), offsets=np.array([0, 1, 1, 1, 1]), horizon=tr.horizon,
                              reason=tr.reason, steps=tr.steps)
    states, mu_pi, mu_d = align(agent.svf(), m.expert.svf)
    x, mu_pi, mu_d = (torch.tensor(v, dtype=torch.float32) for v in (states, mu_pi, mu_d))
    losses = [float(reward_loss(m.reward_net, x, mu_pi, mu_d).detach())]
    for _ in range(3):
        m.reward_update(*align(agent.svf(), m.expert.svf))
        losses.append(float(reward_loss(m.reward_net, x, mu_pi, mu_d).detach()))
    assert losses[0] == 0.0                      # the output layer starts at zero: R ≡ 0
    assert all(b < a for a, b in zip(losses, losses[1:]))
    assert isinstance(m.reward_optimizer, torch.optim.Adam)


def test_linear_reward_output_is_unbounded():
    net = RewardNet(4, 8, generator=torch.Generator().manual_seed(0), output="linear")
    torch.nn.init.constant_(net.net[2].bias, 5.0)
    assert float(net(torch.zeros(1, 4)).detach()[0]) == pytest.approx(5.0)
    tanh = RewardNet(4, 8, output="tanh")
    torch.nn.init.constant_(tanh.net[2].bias, 5.0)
    assert float(tanh(torch.zeros(1, 4)).detach()[0]) == pytest.approx(np.tanh(5.0))
    with pytest.raises(ValueError, match="reward output"):
        RewardNet(4, 8, output="relu")


def test_svf_sizes_match_between_agent_and_expert_at_k(walkers):
    scene, env, fs = walkers
    ex = collect_states(scene, np.arange(4), env, fs)
    ag = collect_states(scene, np.arange(4), env, fs, act=lambda obs, phi: np.full(obs.batch, env.actions.keep))
    np.testing.assert_array_equal(ex.horizon, ag.horizon)
    assert isinstance(ag.svf(), SVF) and ag.svf().mass.sum() == pytest.approx(1.0)


def test_discount_needs_exactly_one_of_gamma_and_horizon():
    assert RlConfig(gamma=None, horizon_s=4.0).discount(0.2) == pytest.approx(0.95)
    with pytest.raises(ValueError, match="rl.gamma .per decision. or rl.horizon_s"):
        RlConfig(gamma=None, horizon_s=None)
