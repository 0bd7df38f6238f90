"""GAIL and AIRL: the discriminators' known answers, AIRL's reward with its absorbing tail, determinism, resume."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch import nn

from socialnav.artifacts import RunFolder
from socialnav.config import AirlConfig, GailConfig, RlConfig
from socialnav.errors import InputError
from socialnav.features.core import make_feature_set
from socialnav.il.adversarial import Airl, Gail
from socialnav.il.demos import demonstrations, transitions
from socialnav.irl.medirl import train
from socialnav.rl.checkpoint import load_checkpoint, load_policy
from socialnav.rl.slots import EpisodeSlots, transition_weight
from tests.support import same_run_bytes

RL = RlConfig(hidden=32, n_steps=4)
GAIL = GailConfig(iterations=2, rl_updates_per_iter=3, disc_hidden=32)
AIRL = AirlConfig(iterations=2, rl_updates_per_iter=3, reward_hidden=32, shaping_hidden=32)


def _gail(tiny, seed=0, cfg=GAIL) -> Gail:
    return Gail(tiny.scene, tiny.expert, tiny.env, tiny.features, cfg, RL, rng=np.random.default_rng(seed),
                generator=torch.Generator().manual_seed(seed))


def _airl(tiny, seed=0, cfg=AIRL) -> Airl:
    return Airl(tiny.scene, tiny.expert, tiny.env, tiny.features, cfg, RL, rng=np.random.default_rng(seed),
                generator=torch.Generator().manual_seed(seed))


def _randomise_outputs(nets, seed=3) -> None:
    """Give the zero-initialised output layers random weights, so a discriminator does not start at 0.5."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for net in nets:
            out = net.net[2]
            out.weight.copy_(torch.randn(out.weight.shape, generator=g))
            out.bias.copy_(torch.randn(out.bias.shape, generator=g))


# ----------------------------------------------------------------------------- discriminators
def test_gail_discriminator_fed_identical_expert_and_agent_batches_outputs_one_half(tiny):
    # With the same batch as expert and agent samples, the loss Σ μ(s)[−log D(s) − log(1 − D(s))] has its minimum
    # at D = 1/2 in every state. Adam with a constant step approaches it but does not settle there: it hovers in a
    # band whose phase depends on the last bit of every float (after 1500 steps, max |D − 1/2| was 0.006 on one
    # CPU float path and 0.013 / 0.021 on others: issue 27). So the test asserts what the maths gives exactly.
    x = torch.tensor(tiny.expert.svf.states, dtype=torch.float32)
    # 1. D = 1/2 is a fixed point: with a zero output layer every logit is exactly 0, the loss's gradient
    #    0.5 μ_agent − 0.5 μ_expert is exactly 0 (the same μ), so no Adam step moves anything, on any CPU.
    t = _gail(tiny, cfg=GAIL.model_copy(update={"disc_steps": 50}))
    row = t.discriminator_update([tiny.expert.trajectories])
    assert torch.equal(torch.sigmoid(t.disc(x)).detach(), torch.full((len(x),), 0.5))
    assert row["disc_expert"] == row["disc_agent"] == pytest.approx(0.5, abs=1e-6)   # 0.5 Σμ, Σμ = 1 in float32
    # 2. From random outputs it goes there: 300 steps (before the hovering) shrink the largest deviation from
    #    above 0.2 to under a tenth of where it started, and the μ-weighted mean of D, what the loss sees, to 1/2.
    t = _gail(tiny, cfg=GAIL.model_copy(update={"disc_steps": 300}))
    _randomise_outputs(t.nets)
    start = (torch.sigmoid(t.disc(x)) - 0.5).abs().max().item()
    assert start > 0.2                                                 # it does not start at the answer
    row = t.discriminator_update([tiny.expert.trajectories])           # agent samples = the demonstrations
    assert (torch.sigmoid(t.disc(x)) - 0.5).abs().max().item() < start / 10
    assert row["disc_expert"] == pytest.approx(row["disc_agent"], abs=1e-12)
    assert row["disc_expert"] == pytest.approx(0.5, abs=1e-3)


def test_gail_discriminator_tells_the_expert_from_another_agent(tiny):
    t = _gail(tiny, cfg=GAIL.model_copy(update={"disc_steps": 100}))
    row = t.discriminator_update(t.agent_samples())                    # the untrained policy's rollouts
    assert row["disc_expert"] > 0.8 and row["disc_agent"] < 0.2
    r = t.state_reward(tiny.expert.svf.states)
    assert (r >= 0).all()                                                 # gail.reward: positive = -log(1 - D)
    logit = _gail(tiny, cfg=GAIL.model_copy(update={"reward": "logit"}))
    logit.disc.load_state_dict(t.disc.state_dict())
    np.testing.assert_allclose(r, torch.nn.functional.softplus(torch.from_numpy(logit.state_reward(
        tiny.expert.svf.states))).numpy(), rtol=1e-5, atol=1e-6)


def test_airl_discriminator_fed_identical_expert_and_agent_batches_outputs_one_half(tiny):
    t = _airl(tiny, cfg=AIRL.model_copy(update={"disc_steps": 1500, "disc_lr": 0.03, "reward_output": "linear"}))
    _randomise_outputs(t.nets)
    with torch.no_grad():       # a uniform policy: f = log π(a|s) = −log 35 is then representable by linear g, h
        nn.init.zeros_(t.policy.action_head.weight)
        nn.init.zeros_(t.policy.action_head.bias)
    demos = demonstrations(tiny.scene, tiny.expert, tiny.env, tiny.features)
    row = t.discriminator_update([demos])                              # agent transitions = the expert's
    ex = transitions(demos)
    x, x2 = (torch.tensor(v, dtype=torch.float32) for v in (ex.states, ex.next_states))
    with torch.no_grad():
        logits = t.g(x) + t.gamma * t.h(x2) - t.h(x) - t.log_pi(ex.states[:, :tiny.features.dim], ex.actions)
    assert (torch.sigmoid(logits) - 0.5).abs().max() < 0.01
    assert row["disc_expert"] == pytest.approx(0.5, abs=0.01) and row["disc_agent"] == pytest.approx(0.5, abs=0.01)


def test_airl_discriminator_tells_the_expert_from_another_agent(tiny):
    t = _airl(tiny, cfg=AIRL.model_copy(update={"disc_steps": 100, "disc_lr": 0.01, "reward_output": "linear"}))
    row = t.discriminator_update(t.agent_samples())
    assert row["disc_expert"] > 0.7 and row["disc_agent"] < 0.3


# ----------------------------------------------------------------------------- AIRL's reward
@pytest.mark.parametrize("weight", [1.0, 0.1])
def test_airl_policy_reward_is_log_d_minus_log_one_minus_d_with_the_absorbing_tail(tiny, weight):
    # weight 1: log D − log(1 − D) = f − log π exactly (Fu et al.); airl.entropy_weight scales the −log π term.
    t = _airl(tiny, cfg=AIRL.model_copy(update={"entropy_weight": weight}))
    _randomise_outputs(t.nets)
    slots = EpisodeSlots(tiny.scene, tiny.expert.cols, tiny.env, tiny.features, t.reward_fn(), t.gamma)
    slots.restart()
    rng = np.random.default_rng(0)
    seen_terminal = seen_live = 0
    for _ in range(60):
        prev_phi, prev_done = slots.phi.copy(), slots.state.done.copy()
        actions = rng.integers(0, 35, slots.batch)
        out = slots.step(actions)
        reached = np.concatenate([out.features, np.stack([slots.state.at_goal, slots.state.collided], 1)], 1)
        prev = np.concatenate([prev_phi, np.zeros((slots.batch, 2), np.uint8)], 1).astype(np.uint8)
        with torch.no_grad():
            xp, xn = (torch.tensor(v, dtype=torch.float32) for v in (prev, reached.astype(np.uint8)))
            f = t.g(xp) + t.gamma * t.h(xn) - t.h(xp)
            r0 = (f - weight * t.log_pi(prev_phi, actions)).numpy()
            r_abs = (t.g(xn) + (t.gamma - 1.0) * t.h(xn)).numpy()
        w = transition_weight(slots.state, t.gamma, tiny.env.control_every)
        terminal = (slots.state.at_goal | slots.state.collided) & ~prev_done
        live = ~prev_done & ~terminal & (w > 0)
        # Σ_j γ^j r_j over the m decisions from the terminal state: r0 once, then r_abs for the m − 1 left.
        np.testing.assert_allclose(out.reward[terminal], (r0 + (w - 1.0) * r_abs)[terminal], rtol=1e-4, atol=1e-4)
        np.testing.assert_allclose(out.reward[live], r0[live], rtol=1e-5, atol=1e-5)
        seen_terminal += int(terminal.sum())
        seen_live += int(live.sum())
        if out.ended.any():
            slots.restart_slots(np.flatnonzero(out.ended))
    assert seen_terminal > 0 and seen_live > 0


# ----------------------------------------------------------------------------- runs
def _run(make, tiny, out, iterations=2, seed=0):
    return train(make(tiny, seed), iterations, RunFolder(out), method="m", seed=seed, fingerprint="f")


@pytest.mark.parametrize("make", [_gail, _airl], ids=["gail", "airl"])
def test_same_seed_gives_identical_checkpoints_and_resume_is_exact(tiny, tmp_path, make):
    rows, _ = _run(make, tiny, tmp_path / "a")
    _run(make, tiny, tmp_path / "b")
    assert [r["iteration"] for r in rows] == [0, 1, 2]
    for col in ("svf_diff", "goal_rate", "collision_rate", "timeout_rate", "mean_return", "solver_policy_loss",
                "disc_loss", "disc_expert", "disc_agent", "sample_goal_rate"):
        assert col in rows[0]
    same_run_bytes(tmp_path / "a", tmp_path / "b")
    _run(make, tiny, tmp_path / "resumed", iterations=1)
    (tmp_path / "resumed" / "history.tsv").unlink()
    _, resumed = _run(make, tiny, tmp_path / "resumed", iterations=2)
    assert resumed == 1
    same_run_bytes(tmp_path / "a", tmp_path / "resumed")
    _run(make, tiny, tmp_path / "c", seed=1)
    a2, c2 = (load_checkpoint(RunFolder(tmp_path / d).checkpoint(2)) for d in ("a", "c"))
    assert not torch.equal(a2["policy"]["action_head.weight"], c2["policy"]["action_head.weight"])


def test_airl_checkpoint_carries_g_as_the_reward_and_gail_none(tiny, tmp_path):
    _run(_airl, tiny, tmp_path / "airl", iterations=1)
    _run(_gail, tiny, tmp_path / "gail", iterations=1)
    policy, reward, meta = load_policy(RunFolder(tmp_path / "airl").checkpoint(1))
    ck = load_checkpoint(RunFolder(tmp_path / "airl").checkpoint(1))
    g = _airl(tiny).g
    g.load_state_dict(ck["discriminator"]["g"])
    x = torch.tensor(tiny.expert.svf.states, dtype=torch.float32)
    torch.testing.assert_close(reward(x), g(x))
    assert meta["hidden"]["reward_output"] == AIRL.reward_output == "tanh"
    assert load_policy(RunFolder(tmp_path / "gail").checkpoint(1))[1] is None


def test_expert_of_another_feature_set_is_refused(tiny, params):
    sam = make_feature_set("sam_gc", params.features, tiny.env)
    with pytest.raises(InputError, match="expert features are risk"):
        Gail(tiny.scene, tiny.expert, tiny.env, sam, GAIL, RL, rng=np.random.default_rng(0),
             generator=torch.Generator().manual_seed(0))


@pytest.mark.parametrize("cls, cfg", [(Gail, GAIL), (Airl, AIRL)], ids=["gail", "airl"])
def test_the_inner_solver_is_the_configured_one_sb3_ppo_too(tiny, cls, cfg):
    pytest.importorskip("stable_baselines3")
    from socialnav.rl.sb3_ppo import SB3PPO

    t = cls(tiny.scene, tiny.expert, tiny.env, tiny.features, cfg, RL.model_copy(update={"solver": "sb3_ppo"}),
            rng=np.random.default_rng(0), generator=torch.Generator().manual_seed(0))
    assert isinstance(t.solver, SB3PPO)
    before = {k: v.clone() for k, v in t.policy.state_dict().items()}
    rows = [t.run_iteration() for _ in range(2)]
    assert np.isfinite([rows[1]["solver_policy_loss"], rows[1]["solver_value_loss"], rows[1]["disc_loss"]]).all()
    assert any(not torch.equal(v, t.policy.state_dict()[k]) for k, v in before.items())
