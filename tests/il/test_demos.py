"""The imitation learners' data: the expert's actions at the decisions, transitions, and their invariants."""

from __future__ import annotations

import numpy as np
import pytest

from socialnav.config import EnvConfig, FeaturesConfig
from socialnav.data.synthetic import scene_from_tracks
from socialnav.demos.svf import collect_states
from socialnav.env.actions import N_ACTIONS
from socialnav.env.replay import EnvParams, Reason
from socialnav.errors import InputError
from socialnav.features.core import make_feature_set
from socialnav.il.demos import action_histogram, demonstrations, transitions
from tests.support import expert_of

KEEP = 17


def _turning_track(fps: float = 25.0) -> np.ndarray:
    """1.0 m/s along +x, then 1.225 m/s at +20° from frame 10 on (a scene's velocity at frame t is the backward
    difference p_t − p_{t−1}): the motion changes between decisions 0 and 1 of k = 10 frames, then holds."""
    turn = np.deg2rad(20.0)
    velocity = np.array([[1.0, 0.0]] * 9 + [[1.225 * np.cos(turn), 1.225 * np.sin(turn)]] * 41)
    return np.concatenate([[[1.0, 5.0]], [1.0, 5.0] + np.cumsum(velocity / fps, axis=0)])


def test_the_expert_action_is_the_action_that_reproduces_its_motion_over_the_interval():
    scene = scene_from_tracks([_turning_track()])
    env = EnvParams.from_config(EnvConfig(control_every=10), scene.fps)
    fs = make_feature_set("risk", FeaturesConfig(), env)
    tr = collect_states(scene, np.array([0]), env, fs)
    # Decision 0 (frame 0, 1 m/s heading 0): at decision 1 the expert heads +20° at 1.225 m/s, exactly one
    # action away: heading index 5 (+20°), speed index 4 (+0.225 m/s) -> a = 7 * 4 + 5 = 33. Then it holds.
    assert tr.actions[0] == 7 * 4 + 5
    assert (tr.actions[1:-1] == KEEP).all()
    assert tr.reason[0] == Reason.GOAL and tr.actions[-1] == -1           # the terminal state takes no action


def test_at_25_hz_almost_every_expert_step_is_keep_and_at_the_default_schedule_far_fewer(real_scene_factory,
                                                                                        params):
    scene = real_scene_factory("students003")
    cols = np.arange(60)
    keep = {}
    for k in (1, 10):
        env = EnvParams.from_config(params.env.model_copy(update={"control_every": k}), scene.fps)
        tr = collect_states(scene, cols, env, make_feature_set("risk", params.features, env))
        h = action_histogram(tr)
        assert h.shape == (N_ACTIONS,) and h.sum() == (tr.actions >= 0).sum()
        keep[k] = h[KEEP] / h.sum()
    assert keep[1] > 0.95 and keep[10] < 0.85       # all 430 pedestrians: 0.970 and 0.732 (docs/results.md)


def test_actions_are_recorded_row_by_row(tiny):
    pattern = np.array([3, 17, 31])

    def act(obs, phi):
        return pattern[phi[:, 0].astype(int) % 3]   # any function of the features

    tr = collect_states(tiny.scene, tiny.expert.cols, tiny.env, tiny.features, act=act)
    stepped = tr.actions >= 0
    np.testing.assert_array_equal(tr.actions[stepped], pattern[tr.states[stepped, 0].astype(int) % 3])
    last = tr.offsets[1:] - 1
    assert (tr.actions[last] == -1).all()          # an episode's last counted decision is never stepped
    assert (tr.t[tr.offsets[:-1]] == 0).all() and (np.diff(tr.t)[np.diff(tr.episode) == 0] == 1).all()


def test_transition_weights_count_every_decision_but_the_first(tiny):
    tr = demonstrations(tiny.scene, tiny.expert, tiny.env, tiny.features)
    np.testing.assert_array_equal(tr.states, tiny.expert.trajectories.states)   # exactly the expert SVF's states
    t = transitions(tr)
    # Per episode: D_p counted decisions -> D_p - 1 transitions (live ones, then the absorbing tail m - 1).
    assert t.weights.sum() == pytest.approx(tr.weights.sum() - tr.horizon.size)
    live = t.actions >= 0
    absorbing = ~live
    np.testing.assert_array_equal(t.states[absorbing], t.next_states[absorbing])
    assert ((t.states[absorbing, -2] > 0) | (t.states[absorbing, -1] > 0)).all()
    # A live transition goes from a counted decision to the next row of the same episode.
    rows = np.flatnonzero((tr.actions >= 0) & (np.arange(len(tr.actions)) + 1 < tr.offsets[tr.episode + 1]))
    np.testing.assert_array_equal(t.next_states[live], tr.states[rows + 1])


def test_stale_expert_features_are_refused(tiny, params):
    env = EnvParams.from_config(params.env.model_copy(update={"control_every": 5}), tiny.scene.fps)
    other = expert_of(tiny.scene, env, make_feature_set("risk", params.features, env), np.arange(8))
    with pytest.raises(InputError, match="stale features"):
        demonstrations(tiny.scene, other, tiny.env, tiny.features)
