"""Checkpoint files: save/load, load_policy, unreadable files (the run-folder layout: tests/test_artifacts.py)."""

from __future__ import annotations

import pytest
import torch

from socialnav.artifacts import RunFolder
from socialnav.errors import InputError
from socialnav.rl.checkpoint import FORMAT, load_checkpoint, load_policy, save_checkpoint
from socialnav.rl.networks import PolicyNet, RewardNet


def test_load_policy_rebuilds_the_networks(tmp_path):
    g = torch.Generator().manual_seed(3)
    policy, reward = PolicyNet(66, 32, generator=g), RewardNet(68, 16, generator=g)
    ck = {"format": FORMAT, "iteration": 4, "method": "irl_risk", "seed": 3, "feature_set": "risk",
          "dims": {"features": 66, "state": 68}, "hidden": {"policy": 32, "reward": 16},
          "row": {"svf_diff": 0.5}, "policy": policy.state_dict(), "reward": reward.state_dict()}
    save_checkpoint(RunFolder(tmp_path).checkpoint(4), ck)
    assert list(RunFolder(tmp_path).checkpoints()) == [4]
    p, r, meta = load_policy(RunFolder(tmp_path).checkpoint(4))
    x = torch.rand(5, 66, generator=g)
    assert torch.equal(p(x)[0], policy(x)[0]) and not p.training
    s = torch.rand(5, 68, generator=g)
    assert torch.equal(r(s), reward(s)) and not r.training
    assert meta == {"feature_set": "risk", "dims": {"features": 66, "state": 68},
                    "hidden": {"policy": 32, "reward": 16}, "method": "irl_risk", "seed": 3, "iteration": 4,
                    "svf_diff": 0.5}
    ck["reward"], ck["hidden"] = None, {"policy": 32, "reward": None}
    save_checkpoint(RunFolder(tmp_path).checkpoint(5), ck)
    _, r, _ = load_policy(RunFolder(tmp_path).checkpoint(5))
    assert r is None


def test_unreadable_checkpoints_are_input_errors(tmp_path):
    with pytest.raises(InputError, match="not found"):
        load_checkpoint(tmp_path / "iter_0.pt")
    (tmp_path / "junk.pt").write_text("not a checkpoint")
    with pytest.raises(InputError, match=r"junk\.pt: damaged checkpoint \(not a readable zip"):
        load_checkpoint(tmp_path / "junk.pt")
    torch.save({"format": 99}, tmp_path / "other.pt")
    with pytest.raises(InputError, match="format"):
        load_checkpoint(tmp_path / "other.pt")
