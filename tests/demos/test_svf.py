"""SVF invariants (socialnav/demos/svf.py): normalisation, absorbing padding, alignment, the agent SVF."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from socialnav.demos.svf import SVF, StateTrajectories, align, collect_states, svf_difference, unique_rows
from socialnav.env.replay import Reason
from socialnav.rl.a2c import greedy_actor
from socialnav.rl.networks import PolicyNet


@pytest.fixture(scope="module")
def rollouts(real_scene_factory, params):
    from socialnav.env.replay import EnvParams
    from socialnav.features.core import make_feature_set

    scene = real_scene_factory("students003")
    env = EnvParams.from_config(params.env, scene.fps)
    fs = make_feature_set("risk", params.features, env)
    cols = np.arange(40)
    policy = PolicyNet(fs.dim, 32, generator=torch.Generator().manual_seed(0))
    return {
        "expert": collect_states(scene, cols, env, fs),
        "keep": collect_states(scene, cols, env, fs, act=lambda obs, phi: np.full(obs.batch, env.actions.keep)),
        "greedy": collect_states(scene, cols, env, fs, act=greedy_actor(policy)),
    }


@pytest.mark.parametrize("kind", ["expert", "keep", "greedy"])
def test_svf_sums_to_one_and_episode_weights_sum_to_horizon(rollouts, kind):
    tr = rollouts[kind]
    svf = tr.svf()
    assert svf.mass.sum() == pytest.approx(1.0, abs=1e-12)
    assert (svf.mass > 0).all()
    per_episode = np.add.reduceat(tr.weights, tr.offsets[:-1])
    np.testing.assert_array_equal(per_episode, tr.horizon)          # absorbing padding to H_p
    # The states are distinct and sorted (one row per exact feature vector).
    assert len(unique_rows(svf.states)[0]) == len(svf.states)


def test_terminal_states_keep_their_features_and_carry_the_rest_of_the_horizon(rollouts):
    tr = rollouts["keep"]
    assert (tr.reason == Reason.COLLISION).any()                     # keep-course does collide on students003
    for b in np.flatnonzero(tr.reason != Reason.TIMEOUT):
        last = tr.offsets[b + 1] - 1
        vec = tr.states[last]
        assert vec[-2:].sum() == 1                                     # one terminal bit
        assert vec[:8].sum() == 1 and vec[8:12].sum() == 1             # features where it ended (default: last)
        assert tr.weights[last] == tr.horizon[b] - tr.t[last]
    timeouts = np.flatnonzero(tr.reason == Reason.TIMEOUT)
    np.testing.assert_array_equal(tr.offsets[timeouts + 1] - tr.offsets[timeouts], tr.horizon[timeouts])


def test_expert_against_itself_is_zero_and_difference_is_bounded(rollouts):
    e = rollouts["expert"].svf()
    assert svf_difference(*align(e, e)[1:]) == 0.0
    for kind in ("keep", "greedy"):
        d = svf_difference(*align(e, rollouts[kind].svf())[1:])
        assert 0.0 < d <= 2.0 + 1e-12


def test_align_puts_both_on_their_union():
    a = SVF(states=np.array([[0, 1], [1, 0]], np.uint8), mass=np.array([0.25, 0.75]))
    b = SVF(states=np.array([[1, 0], [1, 1]], np.uint8), mass=np.array([0.5, 0.5]))
    u, mu_a, mu_b = align(a, b)
    np.testing.assert_array_equal(u, [[0, 1], [1, 0], [1, 1]])
    np.testing.assert_allclose(mu_a, [0.25, 0.75, 0.0])
    np.testing.assert_allclose(mu_b, [0.0, 0.5, 0.5])
    assert svf_difference(mu_a, mu_b) == pytest.approx(0.25 + 0.25 + 0.5)


def test_align_on_real_svfs_preserves_mass(rollouts):
    e, k = rollouts["expert"].svf(), rollouts["keep"].svf()
    u, mu_e, mu_k = align(e, k)
    assert mu_e.sum() == pytest.approx(1.0) and mu_k.sum() == pytest.approx(1.0)
    assert len(u) >= max(len(e.states), len(k.states))
    assert len(u) == len(unique_rows(np.concatenate([e.states, k.states]))[0])
    # Every state of each SVF keeps its own mass in the union.
    rows = {r.tobytes(): i for i, r in enumerate(u)}
    idx = np.array([rows[r.tobytes()] for r in e.states[:50]])
    np.testing.assert_allclose(mu_e[idx], e.mass[:50])


def test_unique_rows_counts_with_weights():
    x = np.array([[1, 2], [0, 0], [1, 2], [0, 0], [3, 3]], np.uint8)
    u, w = unique_rows(x, np.array([1.0, 2.0, 3.0, 4.0, 5.0]))
    np.testing.assert_array_equal(u, [[0, 0], [1, 2], [3, 3]])
    np.testing.assert_allclose(w, [6.0, 4.0, 5.0])


def _trajectories(**change):
    # Two episodes: rows 0-2 and 3-4.
    fields = dict(states=np.zeros((5, 4), np.uint8), weights=np.ones(5), episode=np.array([0, 0, 0, 1, 1]),
                  t=np.array([0, 1, 2, 0, 1]), offsets=np.array([0, 3, 5]), horizon=np.array([3, 2]),
                  reason=np.array([3, 3], np.int8), steps=np.array([3, 2]))
    return StateTrajectories(**{**fields, **change})


@pytest.mark.parametrize(("change", "message"), [
    ({"states": np.zeros((5, 4))}, r"states: expected a uint8 array \[N, D\], got \(5, 4\) float64"),
    ({"states": np.zeros(5, np.uint8)}, r"states: expected a uint8 array \[N, D\], got \(5,\)"),
    ({"weights": np.ones(4)}, r"weights: expected numeric shape \(5,\) \(N = 5 states, B = 2 episodes\), got \(4,\)"),
    ({"episode": np.zeros(5)}, r"episode: expected integer shape \(5,\).*got \(5,\) float64"),
    ({"t": np.zeros((5, 1), int)}, r"t: expected integer shape \(5,\)"),
    ({"offsets": np.array([0, 5])}, r"offsets: expected integer shape \(3,\)"),
    ({"offsets": np.array([0, 3, 4])}, "offsets: expected non-decreasing from 0 to N = 5"),
    ({"reason": np.array([3])}, r"reason: expected integer shape \(2,\)"),
    ({"steps": [3, 2]}, r"steps: expected integer shape \(2,\).*got list"),
    ({"episode": np.array([0, 0, 1, 1, 1])}, r"episode: expected episode b on rows offsets\[b\]:offsets\[b \+ 1\]"),
])
def test_state_trajectories_are_validated(change, message):
    _trajectories()
    with pytest.raises(ValueError, match=f"StateTrajectories.{message}"):
        _trajectories(**change)
