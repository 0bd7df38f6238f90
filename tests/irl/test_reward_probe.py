"""The reward probe's groups and means (``socialnav.irl.reward_probe``), on hand-built ``risk_ttc`` states.

``risk_ttc``'s 82 features: goal blocks (18), φ_R (48: 16 bins × [high, medium, low]), time to contact (16: 4 sectors
× [[0, 1) s, [1, 2) s, [2, 4) s, none]), then the at_goal / collided bits.
"""

from __future__ import annotations

import numpy as np
import pytest

from socialnav.config import Params
from socialnav.demos.expert import expert_demonstrations
from socialnav.env.replay import EnvParams
from socialnav.features.core import make_feature_set
from socialnav.irl.reward_probe import GROUP_SET, aligned, group_means, probe, risk_groups

PARAMS = Params()
ENV = EnvParams.from_config(PARAMS.env, 25.0)
FS = make_feature_set(GROUP_SET, PARAMS.features, ENV)
RISK, TTC = FS.block_slice("risk"), FS.block_slice("ttc")


def _state(ttc_bins=(3, 3, 3, 3), high_bins=(), terminal=None) -> np.ndarray:
    """One state vector: every φ_R bin at low but ``high_bins`` (at high), each sector's ttc bin, a terminal bit."""
    s = np.zeros(FS.dim + 2, np.uint8)
    levels = np.full(16, 2)
    levels[list(high_bins)] = 0
    s[RISK.start + 3 * np.arange(16) + levels] = 1
    s[TTC.start + 4 * np.arange(4) + np.array(ttc_bins)] = 1
    if terminal is not None:
        s[FS.dim + terminal] = 1
    return s


STATES = np.stack([
    _state(ttc_bins=(0, 3, 3, 3)),                 # 0: contact within 1 s ahead, no φ_R high bin
    _state(high_bins=(4,)),                        # 1: no course to contact, one φ_R bin high
    _state(ttc_bins=(3, 1, 3, 3)),                 # 2: contact in [1, 2) s on the left: neither soon nor clear
    _state(ttc_bins=(3, 3, 3, 0), high_bins=(0, 9)),   # 3: soon (right) and high
    _state(ttc_bins=(0, 0, 0, 0), terminal=0),     # 4: terminal (at goal): in no group
    _state(),                                      # 5: clear and free
])


def test_groups_of_hand_built_states():
    g = risk_groups(STATES, FS)
    assert {k: np.flatnonzero(v).tolist() for k, v in g.items()} == {
        "ttc_soon": [0, 3], "ttc_clear": [1, 5], "risk_high": [1, 3], "risk_free": [0, 2, 5]}


def test_the_group_means_and_spread_of_a_known_reward():
    # R = 1 with a course to contact ahead (column of sector 0's first bin), −1 with φ_R bin 4 high, else 0.
    ahead, high4 = TTC.start, RISK.start + 3 * 4

    def reward(x: np.ndarray) -> np.ndarray:
        return x[:, ahead].astype(float) - x[:, high4]

    means = probe(reward, STATES, risk_groups(STATES, FS))
    # Rows 0..3 and 5 (not the terminal 4): R = 1, −1, 0, 0, 0: mean 0, population sd sqrt(2/5).
    assert means == pytest.approx({"ttc_soon": 0.5, "ttc_clear": -0.5, "risk_high": -0.5, "risk_free": 1 / 3,
                                   "std": np.sqrt(2 / 5)})


def test_the_reward_is_never_asked_of_terminal_rows_and_empty_groups_read_none():
    seen = []

    def reward(x: np.ndarray) -> np.ndarray:
        seen.append(x.shape[0])
        return np.zeros(x.shape[0])

    clear_only = STATES[[1, 4, 5]]
    means = probe(reward, clear_only, risk_groups(clear_only, FS))
    assert seen == [2] and means["ttc_soon"] is None and means["ttc_clear"] == 0.0 and means["std"] == 0.0
    assert group_means(np.zeros(2), {"a": np.zeros(2, bool)}) == {"a": None, "std": None}


def test_a_feature_set_without_the_blocks_or_states_of_another_width_are_refused():
    with pytest.raises(ValueError, match="feature set risk has no ttc and risk blocks"):
        risk_groups(STATES[:, :68], make_feature_set("risk", PARAMS.features, ENV))
    with pytest.raises(ValueError, match=r"expected \[N, 84\]"):
        risk_groups(STATES[:, :80], FS)


def test_real_demonstrations_in_two_sets_hold_the_same_rows_and_groups_partition_them(real_scene_factory):
    scene = real_scene_factory("students003")
    ttc = expert_demonstrations(scene, "risk_ttc", PARAMS.env, PARAMS.features).first(60)
    risk = expert_demonstrations(scene, "risk", PARAMS.env, PARAMS.features).first(60)
    assert aligned(risk.trajectories, ttc.trajectories) and not aligned(risk.first(59).trajectories, ttc.trajectories)
    g = risk_groups(ttc.trajectories.states, FS)
    live = ~ttc.trajectories.states[:, -2:].any(axis=1)
    assert not (g["ttc_soon"] & g["ttc_clear"]).any()
    np.testing.assert_array_equal(g["risk_high"] | g["risk_free"], live)
    # The φ_R part of risk_ttc is risk's: the same high-risk states read from either set's rows.
    np.testing.assert_array_equal(ttc.trajectories.states[:, RISK], risk.trajectories.states[:, RISK])
    assert 0 < g["ttc_soon"].sum() < g["ttc_clear"].sum()


def test_the_stage_refuses_a_method_that_was_not_selected_and_writes_nothing(tmp_path):
    from pipeline.reward_probe import run
    from socialnav.errors import InputError

    params = Params.model_validate({"train": {"methods": ["rl_risk", "irl_risk"]}})   # rl_risk learns no reward
    out = tmp_path / "reward_probe.json"
    with pytest.raises(InputError, match=r"irl_risk/selected.json: selection not found; run `socialnav select "
                                         r"--method irl_risk` first"):
        run(params, models=tmp_path / "models", scenes=tmp_path / "scenes", out=out)
    assert not out.exists()
