"""MEDIRL: the reward gradient (Eq. 3) by a known answer, determinism, and exact resume."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import torch

from socialnav.artifacts import RunFolder
from socialnav.config import IrlConfig, RlConfig
from socialnav.demos.svf import SVF, align
from socialnav.errors import InputError
from socialnav.irl.medirl import Medirl, return_per_episode, reward_loss, train
from socialnav.rl.checkpoint import load_checkpoint
from socialnav.rl.networks import RewardNet
from tests.support import same_run_bytes

IRL = IrlConfig(iterations=2, rl_updates_per_iter=3, reward_hidden=32)
RL = RlConfig(hidden=32, n_steps=4)


def test_reward_step_raises_states_the_expert_visits_more():
    # Hand-built state space of two states: the expert visits A more than the agent, B less.
    a, b = [1, 0, 0, 0], [0, 1, 0, 0]
    expert = SVF(states=np.array([a, b], np.uint8), mass=np.array([0.8, 0.2]))
    agent = SVF(states=np.array([b, a], np.uint8), mass=np.array([0.7, 0.3]))
    states, mu_pi, mu_d = align(agent, expert)
    net = RewardNet(4, 16, generator=torch.Generator().manual_seed(0))
    x = torch.tensor(states, dtype=torch.float32)
    before = net(x).detach()
    opt = torch.optim.SGD(net.parameters(), lr=0.1)
    loss = reward_loss(net, x, torch.tensor(mu_pi, dtype=torch.float32), torch.tensor(mu_d, dtype=torch.float32))
    opt.zero_grad()
    loss.backward()
    # Eq. 3: the gradient is Σ_s (μ_π(s) − μ_D(s)) ∇R(s).
    expected = [torch.zeros_like(p) for p in net.parameters()]
    for i in range(2):
        grads = torch.autograd.grad(net(x[i:i + 1]).sum(), list(net.parameters()))
        for e, g in zip(expected, grads):
            e += float(mu_pi[i] - mu_d[i]) * g
    for p, e in zip(net.parameters(), expected):
        torch.testing.assert_close(p.grad, e)
    opt.step()
    after = net(x).detach()
    i_a = int(np.flatnonzero((states == a).all(axis=1))[0])
    i_b = 1 - i_a
    assert after[i_a] > before[i_a] and after[i_b] < before[i_b]


def test_return_per_episode_counts_padding(tiny):
    tr = tiny.expert.trajectories
    assert return_per_episode(tr, lambda v: np.ones(len(v))) == pytest.approx(tr.horizon.mean())


def _trainer(tiny, seed=0, learn_reward=True) -> Medirl:
    return Medirl(tiny.scene, tiny.expert, tiny.env, tiny.features, IRL, RL, learn_reward=learn_reward,
                  rng=np.random.default_rng(seed), generator=torch.Generator().manual_seed(seed))


def _run(tiny, out, iterations=2, seed=0, learn_reward=True):
    method = "irl_risk" if learn_reward else "rl_risk"
    return train(_trainer(tiny, seed, learn_reward), iterations, RunFolder(out), method=method, seed=seed,
                 fingerprint="f")


def _strip(rows):
    """History rows, NaN made comparable."""
    return [{k: ("nan" if isinstance(v, float) and np.isnan(v) else v) for k, v in r.items()} for r in rows]


@pytest.mark.parametrize("learn_reward", [True, False])
def test_same_seed_gives_identical_checkpoints_and_history(tiny, tmp_path, learn_reward):
    rows_a, _ = _run(tiny, tmp_path / "a", learn_reward=learn_reward)
    rows_b, _ = _run(tiny, tmp_path / "b", learn_reward=learn_reward)
    assert [r["iteration"] for r in rows_a] == [0, 1, 2]
    assert list(RunFolder(tmp_path / "a").checkpoints()) == [0, 1, 2]
    same_run_bytes(tmp_path / "a", tmp_path / "b")     # no temporary name, no timing inside: same run, same bytes
    assert _strip(rows_a) == _strip(RunFolder(tmp_path / "a").read_history())
    # Training changed something, and a different seed gives a different run.
    a0, a2 = (load_checkpoint(RunFolder(tmp_path / "a").checkpoint(k)) for k in (0, 2))
    assert not torch.equal(a0["policy"]["action_head.weight"], a2["policy"]["action_head.weight"])
    if learn_reward:
        assert not torch.equal(a0["reward"]["net.0.weight"], a2["reward"]["net.0.weight"])
    else:
        assert a2["reward"] is None
    _run(tiny, tmp_path / "c", seed=1, learn_reward=learn_reward)
    c2 = load_checkpoint(RunFolder(tmp_path / "c").checkpoint(2))
    assert not torch.equal(a2["policy"]["action_head.weight"], c2["policy"]["action_head.weight"])


def test_resume_matches_an_uninterrupted_run(tiny, tmp_path):
    _run(tiny, tmp_path / "full", iterations=2)
    rows_1, resumed = _run(tiny, tmp_path / "resumed", iterations=1)
    assert resumed is None and len(rows_1) == 2
    (tmp_path / "resumed" / "history.tsv").unlink()    # dvc persists checkpoints only: rows come from them
    rows, resumed = _run(tiny, tmp_path / "resumed", iterations=2)      # a fresh process would do the same
    assert resumed == 1 and [r["iteration"] for r in rows] == [0, 1, 2]
    same_run_bytes(tmp_path / "full", tmp_path / "resumed")


def test_resume_drops_history_rows_after_the_last_checkpoint(tiny, tmp_path):
    _run(tiny, tmp_path / "full", iterations=2)
    shutil.copytree(tmp_path / "full", tmp_path / "cut")
    RunFolder(tmp_path / "cut").checkpoint(2).unlink()      # interrupted after writing row 2 but before its checkpoint
    with open(tmp_path / "cut" / "history.tsv", "a") as f:
        f.write("\t".join(["3"] + ["0.5"] * 8) + "\n")
    rows, resumed = _run(tiny, tmp_path / "cut", iterations=2)
    assert resumed == 1
    assert _strip(rows) == _strip(RunFolder(tmp_path / "full").read_history())
    same_run_bytes(tmp_path / "full", tmp_path / "cut")


def test_checkpoints_of_another_configuration_are_discarded(tiny, tmp_path):
    _run(tiny, tmp_path / "run", iterations=2)
    _run(tiny, tmp_path / "other", iterations=1, seed=1)
    with pytest.warns(UserWarning, match="different run configuration"):
        rows, resumed = train(_trainer(tiny, seed=1), 1, RunFolder(tmp_path / "run"), method="irl_risk", seed=1,
                              fingerprint="f")
    assert resumed is None and list(RunFolder(tmp_path / "run").checkpoints()) == [0, 1]
    same_run_bytes(tmp_path / "run", tmp_path / "other")
    assert len(RunFolder(tmp_path / "run").read_history()) == 2


def test_checkpoints_of_an_older_format_are_discarded_and_the_run_starts_afresh(tiny, tmp_path):
    from socialnav.rl.checkpoint import save_checkpoint

    _run(tiny, tmp_path / "fresh", iterations=1)
    _run(tiny, tmp_path / "old", iterations=1)
    for path in RunFolder(tmp_path / "old").checkpoints().values():   # as format 1 wrote them
        ck = load_checkpoint(path)
        ck["format"], ck["a2c"] = 1, ck.pop("solver")
        save_checkpoint(path, ck)
    with pytest.warns(UserWarning, match=r"checkpoints of an older checkpoint format \(this code writes format 2\) "
                                         "are discarded"):
        rows, resumed = _run(tiny, tmp_path / "old", iterations=1)
    assert resumed is None and [r["iteration"] for r in rows] == [0, 1]
    same_run_bytes(tmp_path / "fresh", tmp_path / "old")


def test_expert_of_another_feature_set_is_refused(tiny, params):
    from socialnav.features.core import make_feature_set

    sam = make_feature_set("sam_gc", params.features, tiny.env)
    with pytest.raises(InputError, match="expert features are risk"):
        Medirl(tiny.scene, tiny.expert, tiny.env, sam, IRL, RL, learn_reward=True,
               rng=np.random.default_rng(0), generator=torch.Generator().manual_seed(0))
