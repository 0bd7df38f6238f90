"""train.pool_sample: a training pool costs what N pedestrians do, deterministically, and a small pool is untouched."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from socialnav.artifacts import RunFolder
from socialnav.config import GailConfig, IrlConfig, RlConfig
from socialnav.il.adversarial import Gail
from socialnav.irl.medirl import Medirl, train
from socialnav.rl.checkpoint import load_checkpoint
from tests.support import same_run_bytes

IRL = IrlConfig(iterations=2, rl_updates_per_iter=2, reward_hidden=32)
RL = RlConfig(hidden=32, n_steps=4)
N = 3   # of the tiny setup's 8 pedestrians


def _medirl(tiny, pool_sample=None, seed=0) -> Medirl:
    return Medirl(tiny.scene, tiny.expert, tiny.env, tiny.features, IRL, RL, learn_reward=True,
                  rng=np.random.default_rng(seed), generator=torch.Generator().manual_seed(seed),
                  pool_sample=pool_sample)


def _run(trainer, out, iterations=2, seed=0):
    return train(trainer, iterations, RunFolder(out), method="irl_risk", seed=seed, fingerprint="f")


@pytest.mark.parametrize("pool_sample", [8, 100])
def test_a_pool_no_larger_than_the_sample_trains_exactly_as_without_one(tiny, tmp_path, pool_sample):
    _run(_medirl(tiny), tmp_path / "all")
    _run(_medirl(tiny, pool_sample), tmp_path / "capped")
    same_run_bytes(tmp_path / "all", tmp_path / "capped")
    for k in (0, 2):
        a, b = (load_checkpoint(RunFolder(tmp_path / r).checkpoint(k)) for r in ("all", "capped"))
        assert torch.equal(a["policy"]["action_head.weight"], b["policy"]["action_head.weight"])
        assert torch.equal(a["reward"]["net.0.weight"], b["reward"]["net.0.weight"])


def test_a_sampled_iteration_runs_n_slots_and_n_rollouts_drawn_by_the_seed(tiny):
    t = _medirl(tiny, N)
    assert t.solver.batch == N                                   # the solver's slots: N, not the pool's 8
    order = t.solver.slots.order
    assert sorted(order.tolist()) == sorted(tiny.expert.cols.tolist())   # the queue cycles over the whole pool
    drawn = [t.iteration_sample() for _ in range(6)]
    for cols, expert in drawn:
        assert cols.size == N == expert.cols.size and np.array_equal(cols, expert.cols)
        assert set(cols) <= set(tiny.expert.cols.tolist()) and np.all(np.diff(cols) > 0)   # distinct, pool order
        assert expert.svf.mass.sum() == pytest.approx(1.0)       # the sample's own SVF, renormalised
    assert len({tuple(c) for c, _ in drawn}) > 1                 # drawn afresh each iteration
    again = _medirl(tiny, N)                                     # the same seed draws the same
    assert np.array_equal(again.solver.slots.order, order)
    assert all(np.array_equal(again.iteration_sample()[0], c) for c, _ in drawn)
    other = _medirl(tiny, N, seed=1)
    assert not all(np.array_equal(other.iteration_sample()[0], c) for c, _ in drawn)


def test_a_sampled_run_measures_its_sample_and_resumes_exactly(tiny, tmp_path):
    rows, _ = _run(_medirl(tiny, N), tmp_path / "full")
    for r in rows:   # rates of N episodes
        for key in ("goal_rate", "collision_rate", "timeout_rate"):
            assert r[key] * N == pytest.approx(round(r[key] * N))
    _run(_medirl(tiny, N), tmp_path / "resumed", iterations=1)
    (tmp_path / "resumed" / "history.tsv").unlink()
    _, resumed = _run(_medirl(tiny, N), tmp_path / "resumed")
    assert resumed == 1
    same_run_bytes(tmp_path / "full", tmp_path / "resumed")
    _run(_medirl(tiny), tmp_path / "all")
    assert (tmp_path / "full" / "history.tsv").read_bytes() != (tmp_path / "all" / "history.tsv").read_bytes()


def test_gail_samples_its_agent_rollouts_too(tiny):
    t = Gail(tiny.scene, tiny.expert, tiny.env, tiny.features, GailConfig(iterations=1, rl_updates_per_iter=1,
             disc_hidden=16), RL, rng=np.random.default_rng(0), generator=torch.Generator().manual_seed(0),
             pool_sample=N)
    assert t.solver.batch == N
    row = t.run_iteration()
    assert row["goal_rate"] * N == pytest.approx(round(row["goal_rate"] * N))
    assert row["sample_goal_rate"] * N == pytest.approx(round(row["sample_goal_rate"] * N))
