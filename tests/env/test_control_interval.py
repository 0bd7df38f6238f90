"""The control interval (env.control_every = k): a decision applied once, held for k frames, checked every frame."""

from __future__ import annotations

import numpy as np
import pytest

from socialnav.config import EnvConfig, FeaturesConfig
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.demos.svf import collect_states
from socialnav.env.replay import (
    EnvParams,
    Reason,
    decision_horizons,
    decisions_taken,
    reset,
    step,
    step_decision,
    step_ground_truth_decision,
)
from socialnav.features.core import make_feature_set

K = 10
P = EnvParams.from_config(EnvConfig(control_every=K), fps=25.0)


def _scene(extra=()):
    corners = [np.tile([[-10.0, -10.0]], (200, 1)), np.tile([[10.0, 10.0]], (200, 1))]
    return scene_from_tracks([straight_track((1.0, 1.0), (1.0, 0.0), 200)] + list(extra) + corners)


def test_decision_horizons_and_decisions_taken():
    np.testing.assert_array_equal(decision_horizons(np.array([113, 10, 11, 1]), 10), [12, 1, 2, 1])
    np.testing.assert_array_equal(decision_horizons(np.array([113]), 1), [113])
    np.testing.assert_array_equal(decisions_taken(np.array([0, 1, 10, 11, 20]), 10), [0, 1, 1, 2, 2])


def test_a_decision_is_applied_once_and_held_for_k_frames():
    scene = _scene()
    s, _ = reset(scene, np.array([0]), P)
    a = P.actions.index(6, 4)                                  # +30 deg, +0.225 m/s, once
    s2, obs = step_decision(scene, s, np.array([a]), P)
    assert s2.t[0] == K and s2.frame[0] == s.frame[0] + K
    assert np.rad2deg(s2.heading[0]) == pytest.approx(30.0)
    assert s2.speed[0] == pytest.approx(1.225, abs=1e-5)      # not 1 + 10 * 0.225
    step_len = 1.225 * P.dt
    np.testing.assert_allclose(s2.pos[0] - s.pos[0], K * step_len * np.array([np.cos(np.pi / 6), 0.5]), atol=1e-5)
    # The orientation-change feature sees the turn of the whole decision interval.
    assert s2.prev_heading[0] == pytest.approx(s.heading[0]) and obs.prev_heading[0] == s2.prev_heading[0]


def test_k_equal_one_is_a_plain_step():
    scene = _scene()
    p1 = EnvParams.from_config(EnvConfig(control_every=1), fps=25.0)
    s, _ = reset(scene, np.array([0]), p1)
    a, b = step_decision(scene, s, np.array([5]), p1)[0], step(scene, s, np.array([5]), p1)[0]
    np.testing.assert_array_equal(a.pos, b.pos)
    assert a.t[0] == b.t[0] == 1


def test_a_collision_inside_the_interval_ends_the_episode_there():
    # A pedestrian standing 0.4 m ahead: at 1 m/s (0.04 m/frame) contact (< 0.24 m) starts at frame 5.
    blocker = np.tile([[1.4, 1.0]], (200, 1))
    scene = _scene([blocker])
    s, _ = reset(scene, np.array([0]), P)
    s2, obs = step_decision(scene, s, np.array([P.actions.keep]), P)
    assert s2.done[0] and s2.reason[0] == Reason.COLLISION and obs.collided[0]
    assert s2.t[0] == 5
    np.testing.assert_allclose(s2.pos[0], [1.0 + 5 * 0.04, 1.0], atol=1e-5)


def test_ground_truth_decisions_and_the_expert_svf_count_decisions():
    scene = _scene()
    s, _ = reset(scene, np.array([0]), P)
    s2, _ = step_ground_truth_decision(scene, s, P)
    np.testing.assert_allclose(s2.pos[0], [1.0 + K * 0.04, 1.0], atol=1e-5)
    fs = make_feature_set("risk", FeaturesConfig(), P)
    tr = collect_states(scene, np.array([0]), P, fs)
    H = int(np.ceil(1.5 * 199))                                # frames
    D = -(-H // K)                                             # decisions
    assert tr.horizon[0] == D
    assert tr.weights.sum() == pytest.approx(D)                # every counted decision, padding included
    # The walk of 199 frames reaches its goal (within 0.3 m) at frame 192: decision 20, counted at d = 20.
    assert tr.reason[0] == Reason.GOAL and tr.states.shape[0] == 21
    assert tr.states[-1, -2] == 1 and tr.weights[-1] == D - 20
    assert tr.svf().mass.sum() == pytest.approx(1.0)
