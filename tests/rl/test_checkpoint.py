"""Checkpoint files: save/load, load_policy, unreadable files (the run-folder layout: tests/test_artifacts.py)."""

from __future__ import annotations

import pytest
import torch

from socialnav.artifacts import HISTORY_COLUMNS, RunFolder
from socialnav.errors import InputError
from socialnav.rl.checkpoint import FORMAT, CheckpointFormatError, load_checkpoint, load_policy, save_checkpoint
from socialnav.rl.networks import PolicyNet, RewardNet


def test_load_policy_rebuilds_the_networks(tmp_path):
    g = torch.Generator().manual_seed(3)
    policy, reward = PolicyNet(66, 32, generator=g), RewardNet(68, 16, generator=g)
    ck = {"format": FORMAT, "iteration": 4, "method": "irl_risk", "seed": 3, "feature_set": "risk",
          "dims": {"features": 66, "state": 68}, "hidden": {"policy": 32, "reward": 16},
          "fingerprint": "f" * 16, "row": {c: (4 if c == "iteration" else 0.5) for c in HISTORY_COLUMNS},
          "policy": policy.state_dict(), "reward": reward.state_dict()}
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
    torch.save({"policy": {}}, tmp_path / "nameless.pt")
    with pytest.raises(InputError, match=r"nameless\.pt: not a socialnav checkpoint \(no format key\)"):
        load_checkpoint(tmp_path / "nameless.pt")


def test_a_format_1_checkpoint_is_refused_naming_the_move_and_the_remedy(tmp_path):
    # Format 1 kept the policy solver's state under "a2c"; loading one must say so, never KeyError later.
    save_checkpoint(tmp_path / "iter_0.pt", {"format": 1, "a2c": {"queue": [0]}})
    with pytest.raises(CheckpointFormatError, match=r"iter_0\.pt: a checkpoint of format 1, this code reads "
                                                    r"format 2 \(the solver's state moved from 'a2c' to 'solver'\)"
                                                    r"; rerun `socialnav train`"):
        load_checkpoint(tmp_path / "iter_0.pt")
    assert FORMAT == 2 and issubclass(CheckpointFormatError, InputError)


@pytest.mark.parametrize("change, message", [
    (lambda ck: ck.pop("fingerprint"), r"key 'fingerprint': expected str, got nothing \(missing\)"),
    (lambda ck: ck.update(seed="0"), r"key 'seed': expected int, got '0'"),
    (lambda ck: ck.update(iteration=-1), r"key 'iteration': expected >= 0, got -1"),
    (lambda ck: ck["row"].pop("svf_diff"), r"key 'row': expected a history row with the columns .* lacks "
                                           r"\['svf_diff'\]"),
    (lambda ck: ck["dims"].pop("state"), r"key 'dims': expected the keys 'features' and 'state', lacks 'state'"),
])
def test_a_checkpoint_with_damaged_metadata_is_refused_naming_the_key(tmp_path, change, message):
    ck = {"format": FORMAT, "method": "irl_risk", "seed": 0, "iteration": 3, "feature_set": "risk",
          "dims": {"features": 66, "state": 68}, "hidden": {"policy": 32, "reward": 32, "reward_output": "tanh"},
          "fingerprint": "f" * 16, "row": {c: (3 if c == "iteration" else float("nan")) for c in HISTORY_COLUMNS}}
    save_checkpoint(tmp_path / "good.pt", ck)
    assert load_checkpoint(tmp_path / "good.pt")["iteration"] == 3     # NaN losses (iteration 0's) are fine
    change(ck)
    save_checkpoint(tmp_path / "bad.pt", ck)
    with pytest.raises(InputError, match=r"bad\.pt: " + message):
        load_checkpoint(tmp_path / "bad.pt")
