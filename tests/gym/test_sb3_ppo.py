"""SB3 PPO as the solver (rl.solver: sb3_ppo): the PolicyNet is the SB3 policy, equal environment steps to A2C,
same seed → identical runs, exact resume, and checkpoints that load and evaluate like A2C's."""

from __future__ import annotations

import numpy as np
import pytest
import torch

pytest.importorskip("stable_baselines3", reason="the sb3 extra is not installed (pip install -e '.[sb3]')")

from socialnav.artifacts import RunFolder  # noqa: E402
from socialnav.config import FeaturesConfig, IrlConfig, RlConfig  # noqa: E402
from socialnav.control.learned import LearnedPolicy  # noqa: E402
from socialnav.eval.rollout import rollout_scene  # noqa: E402
from socialnav.irl.medirl import Medirl, train  # noqa: E402
from socialnav.rl.checkpoint import load_checkpoint, load_policy  # noqa: E402
from socialnav.rl.networks import PolicyNet  # noqa: E402
from socialnav.rl.sb3_ppo import SB3PPO  # noqa: E402
from tests.support import same_run_bytes  # noqa: E402

IRL = IrlConfig(iterations=2, rl_updates_per_iter=2, reward_hidden=16)
RL = RlConfig(hidden=16, n_steps=4, solver="sb3_ppo", ppo_epochs=2, ppo_minibatches=2)


def _trainer(tiny, seed=0, learn_reward=True, rl=RL) -> Medirl:
    return Medirl(tiny.scene, tiny.expert, tiny.env, tiny.features, IRL, rl, learn_reward=learn_reward,
                  rng=np.random.default_rng(seed), generator=torch.Generator().manual_seed(seed))


def _run(tiny, out, iterations=2, seed=0, learn_reward=True):
    method = "irl_risk" if learn_reward else "rl_risk"
    return train(_trainer(tiny, seed, learn_reward), iterations, RunFolder(out), method=method, seed=seed,
                 fingerprint="f")


def _checkpoint(out, k):
    return load_checkpoint(RunFolder(out).checkpoint(k))


def test_the_sb3_policy_is_the_policy_net_and_ppo_takes_a2c_env_steps(tiny):
    trainer = _trainer(tiny, learn_reward=False)
    ppo = trainer.solver
    assert isinstance(ppo, SB3PPO)
    assert {id(p) for p in ppo.model.policy.parameters()} == {id(p) for p in trainer.policy.parameters()}
    x = torch.rand(5, tiny.features.dim)
    logits, value = trainer.policy(x)
    with torch.no_grad():
        dist = ppo.model.policy.get_distribution(x)
        torch.testing.assert_close(dist.distribution.logits, torch.log_softmax(logits, -1))
        torch.testing.assert_close(ppo.model.policy.predict_values(x).squeeze(-1), value)
    before = {k: v.clone() for k, v in trainer.policy.state_dict().items()}
    stats = ppo.train(3)
    # One PPO iteration per A2C update: n_steps decisions in every slot (A2C: rl.n_steps x batch per update).
    assert ppo.model.num_timesteps == 3 * RL.n_steps * ppo.batch and ppo.batch == tiny.expert.cols.size
    assert len(ppo.model.losses) == 3 and np.isfinite([stats.policy_loss, stats.value_loss, stats.entropy]).all()
    assert any(not torch.equal(v, trainer.policy.state_dict()[k]) for k, v in before.items())
    assert np.isnan(ppo.train(0).policy_loss) and ppo.model.num_timesteps == 3 * RL.n_steps * ppo.batch


@pytest.mark.parametrize("learn_reward", [True, False])
def test_same_seed_gives_identical_sb3_runs(tiny, tmp_path, learn_reward):
    rows_a, _ = _run(tiny, tmp_path / "a", learn_reward=learn_reward)
    rows_b, _ = _run(tiny, tmp_path / "b", learn_reward=learn_reward)
    same_run_bytes(tmp_path / "a", tmp_path / "b")       # every checkpoint and history.tsv, byte for byte
    a0, a2 = _checkpoint(tmp_path / "a", 0), _checkpoint(tmp_path / "a", 2)
    assert not torch.equal(a0["policy"]["action_head.weight"], a2["policy"]["action_head.weight"])
    _run(tiny, tmp_path / "c", seed=1, learn_reward=learn_reward)
    c2 = _checkpoint(tmp_path / "c", 2)
    assert not torch.equal(a2["policy"]["action_head.weight"], c2["policy"]["action_head.weight"])


def test_sb3_resume_matches_an_uninterrupted_run(tiny, tmp_path):
    _run(tiny, tmp_path / "full", iterations=2)
    _run(tiny, tmp_path / "resumed", iterations=1)
    rows, resumed = _run(tiny, tmp_path / "resumed", iterations=2)    # a new trainer, as a fresh process
    assert resumed == 1 and [r["iteration"] for r in rows] == [0, 1, 2]
    same_run_bytes(tmp_path / "full", tmp_path / "resumed")


def test_sb3_checkpoints_load_and_evaluate_like_a2c_ones(tiny, tmp_path):
    _run(tiny, tmp_path / "run", iterations=1)
    policy, reward, meta = load_policy(RunFolder(tmp_path / "run").checkpoint(1))
    assert isinstance(policy, PolicyNet) and reward is not None and meta["feature_set"] == "risk"
    controller = LearnedPolicy(tiny.env, "irl_risk", policy, tiny.features, reward)
    traces = rollout_scene(tiny.scene, np.arange(3), controller, tiny.env, FeaturesConfig(), method="irl_risk",
                           seed=0, dataset="students003")
    assert len(traces) == 3 and all(t.reason > 0 for t in traces)

