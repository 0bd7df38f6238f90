"""Behaviour cloning: the held-out split, early stopping, its selection rule, determinism and exact resume."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from socialnav.artifacts import RunFolder
from socialnav.config import BcConfig, RlConfig
from socialnav.il.bc import BehaviourCloning, split_pedestrians
from socialnav.irl.medirl import train
from socialnav.rl.checkpoint import load_checkpoint, load_policy
from socialnav.selection.rules import best_row
from tests.support import same_run_bytes

RL = RlConfig(hidden=32)
BC = BcConfig(epochs=3, batch_size=32, holdout=0.25, patience=2)


def _bc(tiny, seed=0, cfg=BC) -> BehaviourCloning:
    return BehaviourCloning(tiny.scene, tiny.expert, tiny.env, tiny.features, cfg, RL, rng=np.random.default_rng(seed),
                            generator=torch.Generator().manual_seed(seed))


def test_held_out_pedestrians_are_drawn_by_the_seed_and_never_fitted(tiny):
    a, b = _bc(tiny, 0), _bc(tiny, 1)
    assert a.held_out.sum() == 2 and b.held_out.sum() == 2               # round(0.25 * 8)
    assert not np.array_equal(a.held_out, b.held_out)
    demos = a.demos
    decided = demos.actions >= 0
    fit_rows = decided & ~a.held_out[demos.episode]
    assert a.fit_y.numel() == fit_rows.sum() and a.val_y.numel() == (decided & a.held_out[demos.episode]).sum()
    torch.testing.assert_close(a.fit_x, torch.tensor(demos.states[fit_rows, :tiny.features.dim], dtype=torch.float32))
    assert split_pedestrians(8, 0.0, np.random.default_rng(0)).sum() == 0
    assert split_pedestrians(3, 0.01, np.random.default_rng(0)).sum() == 1   # at least one when asked for
    assert split_pedestrians(3, 0.99, np.random.default_rng(0)).sum() == 2   # and one left to fit


def test_training_lowers_the_loss_and_the_rows_carry_the_medirl_columns(tiny):
    t = _bc(tiny, cfg=BC.model_copy(update={"epochs": 5, "patience": 5}))
    rows = [t.run_iteration() for _ in range(4)]
    assert rows[-1]["bc_train_loss"] < rows[0]["bc_train_loss"] - 0.5
    assert rows[0]["bc_train_loss"] == pytest.approx(math.log(35), abs=0.3)     # the untrained policy: ~uniform
    for col in ("svf_diff", "goal_rate", "collision_rate", "timeout_rate", "mean_return", "solver_policy_loss"):
        assert col in rows[0]
    assert math.isnan(rows[1]["mean_return"]) and math.isnan(rows[1]["solver_policy_loss"])   # no reward, no solver


def test_early_stopping_ends_the_run_patience_epochs_after_the_lowest_held_out_loss(tiny, tmp_path):
    # A large step overfits the 6 fitted pedestrians quickly, so the held-out loss turns up well before 40 epochs.
    cfg = BC.model_copy(update={"epochs": 40, "patience": 2, "lr": 0.05, "batch_size": 8})
    rows, _ = train(_bc(tiny, cfg=cfg), cfg.epochs, RunFolder(tmp_path / "r"), method="bc_risk", seed=0,
                    fingerprint="f")
    best = best_row(rows, "bc_val_loss")
    assert len(rows) - 1 < cfg.epochs
    assert rows[-1]["iteration"] - best["iteration"] == cfg.patience
    assert best["bc_val_loss"] == min(r["bc_val_loss"] for r in rows)
    # Resumed, a stopped run stays stopped: nothing more is trained.
    again, resumed = train(_bc(tiny, cfg=cfg), cfg.epochs, RunFolder(tmp_path / "r"), method="bc_risk", seed=0,
                           fingerprint="f")
    assert resumed == rows[-1]["iteration"] and len(again) == len(rows)


def _run(tiny, out, epochs=3, seed=0):
    return train(_bc(tiny, seed), epochs, RunFolder(out), method="bc_risk", seed=seed, fingerprint="f")


def test_same_seed_gives_identical_checkpoints_and_resume_is_exact(tiny, tmp_path):
    rows, _ = _run(tiny, tmp_path / "a")
    _run(tiny, tmp_path / "b")
    assert [r["iteration"] for r in rows] == [0, 1, 2, 3]
    same_run_bytes(tmp_path / "a", tmp_path / "b")
    assert RunFolder(tmp_path / "a").read_history()[1]["bc_val_loss"] == rows[1]["bc_val_loss"]
    _run(tiny, tmp_path / "resumed", epochs=1)
    (tmp_path / "resumed" / "history.tsv").unlink()
    _, resumed = _run(tiny, tmp_path / "resumed", epochs=3)
    assert resumed == 1
    same_run_bytes(tmp_path / "a", tmp_path / "resumed")
    _run(tiny, tmp_path / "c", seed=1)
    a3, c3 = (load_checkpoint(RunFolder(tmp_path / d).checkpoint(3)) for d in ("a", "c"))
    assert not torch.equal(a3["policy"]["action_head.weight"], c3["policy"]["action_head.weight"])
    policy, reward, meta = load_policy(RunFolder(tmp_path / "a").checkpoint(3))
    assert reward is None and meta["iteration"] == 3
