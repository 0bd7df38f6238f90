"""Known-answer and invariant tests of the batched replay environment."""

from __future__ import annotations

import numpy as np
import pytest

from socialnav.config import EnvConfig
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env.actions import N_ACTIONS, ActionTable
from socialnav.env.replay import EnvParams, Reason, action_for_motion, reset, step, step_ground_truth

P = EnvParams.from_config(EnvConfig(), fps=25.0)


def test_action_table_layout():
    a = np.arange(N_ACTIONS)
    assert P.actions.keep == 17
    assert P.actions.dh[17] == 0 and P.actions.dv[17] == 0
    np.testing.assert_allclose(np.rad2deg(P.actions.dh[a % 7 == 0]), -30.0)
    np.testing.assert_allclose(np.rad2deg(P.actions.dh[a % 7 == 6]), 30.0)
    np.testing.assert_allclose(P.actions.dv[a // 7 == 4], 0.225)
    assert P.actions.index(3, 2) == 17


def test_action_table_needs_a_keep_action():
    # The hold between decisions and keep_course need an action that changes neither heading nor speed.
    with pytest.raises(ValueError, match=r"heading_deltas_deg: expected a zero change"):
        ActionTable.from_deltas([-35.0, -25.0, -15.0, -5.0, 5.0, 15.0, 25.0], [-0.2, -0.1, 0.0, 0.1, 0.2])
    with pytest.raises(ValueError, match=r"speed_deltas: expected a zero change"):
        ActionTable.from_deltas([-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0], [-0.2, -0.1, 0.05, 0.1, 0.2])
    shifted = ActionTable.from_deltas([-60.0, -50.0, -40.0, -30.0, -20.0, -10.0, 0.0], [0.0, 0.1, 0.2, 0.3, 0.4])
    assert shifted.keep == 6 and shifted.dh[6] == 0 and shifted.dv[6] == 0


def _walker_scene(n=60, v=(1.0, 0.0), extra=()):
    # Two far-away standing pedestrians span the scene bounds [-10, 10]^2.
    corners = [np.tile([[-10.0, -10.0]], (n, 1)), np.tile([[10.0, 10.0]], (n, 1))]
    tracks = [straight_track((1.0, 1.0), v, n)] + list(extra) + corners
    return scene_from_tracks(tracks)


def test_keep_course_moves_speed_times_dt():
    scene = _walker_scene()
    s, _ = reset(scene, np.array([0]), P)
    assert s.heading[0] == pytest.approx(0.0) and s.speed[0] == pytest.approx(1.0, abs=1e-5)
    s2, _ = step(scene, s, np.array([P.actions.keep]), P)
    np.testing.assert_allclose(s2.pos[0] - s.pos[0], [1.0 * 0.04, 0.0], atol=1e-6)
    assert s2.t[0] == 1 and s2.frame[0] == s.frame[0] + 1


def test_turn_and_speed_update():
    scene = _walker_scene()
    s, _ = reset(scene, np.array([0]), P)
    a = P.actions.index(6, 4)  # +30 deg, +0.225 m/s
    s2, _ = step(scene, s, np.array([a]), P)
    assert np.rad2deg(s2.heading[0]) == pytest.approx(30.0)
    assert s2.speed[0] == pytest.approx(1.225, abs=1e-5)
    np.testing.assert_allclose(s2.pos[0] - s.pos[0], 1.225 * 0.04 * np.array([np.cos(np.pi / 6), 0.5]), atol=1e-6)
    # speed clipped to [0, v_max]
    s3, _ = reset(scene, np.array([0]), P, speed=np.array([1.7]))
    s3, _ = step(scene, s3, np.array([P.actions.index(3, 4)]), P)
    assert s3.speed[0] == pytest.approx(1.8)
    s4, _ = reset(scene, np.array([0]), P, speed=np.array([0.1]))
    s4, _ = step(scene, s4, np.array([P.actions.index(3, 0)]), P)
    assert s4.speed[0] == 0.0


def test_ground_truth_retraces_and_reaches_goal():
    # A curved walk with a pause in the middle.
    t = np.linspace(0, np.pi, 80)
    curve = np.stack([2 + np.cos(t) * 2, 2 + np.sin(t) * 2], axis=1)
    track = np.concatenate([curve[:40], np.repeat(curve[39:40], 10, axis=0), curve[40:]])
    other = straight_track((0.0, 9.0), (0.5, 0.0), 90)
    scene = scene_from_tracks([track, other])
    s, _ = reset(scene, np.array([0]), P)
    path = [s.pos[0].copy()]
    while not s.done[0]:
        s, _ = step_ground_truth(scene, s, P)
        path.append(s.pos[0].copy())
    path = np.array(path)
    np.testing.assert_allclose(path, track[: len(path)], atol=1e-6)
    assert s.reason[0] == Reason.GOAL and s.at_goal[0] and not s.collided[0]
    assert np.linalg.norm(s.pos[0] - track[-1]) <= P.goal_radius


def test_collision_fires_exactly_at_overlap():
    # Agent starts at x=1 moving +x at 1 m/s; a standing pedestrian at x = 1 + 0.04*k + gap.
    standing = np.tile([[2.0, 1.0]], (60, 1))
    scene = _walker_scene(extra=[standing])
    s, _ = reset(scene, np.array([0]), P)
    hit_step = None
    for k in range(1, 40):
        s, _ = step(scene, s, np.array([P.actions.keep]), P)
        if s.done[0]:
            hit_step = k
            break
    # distance after k steps: 1 - 0.04 k ; overlap when < 0.24 -> k > 19 -> first k = 20 (d=0.2)
    d_prev = 1.0 - 0.04 * (hit_step - 1)
    d_hit = 1.0 - 0.04 * hit_step
    assert d_hit < 0.24 <= d_prev + 1e-9
    assert s.reason[0] == Reason.COLLISION and s.collided[0] and not s.at_goal[0]
    # Without termination the contact is counted once and the episode goes on.
    s, _ = reset(scene, np.array([0]), P)
    for _ in range(30):
        s, _ = step(scene, s, np.array([P.actions.keep]), P, terminate_on_collision=False)
    assert not s.done[0] and s.contacts[0] == 1 and s.ever_collided[0]


def test_absorbing_terminal_state_does_not_move():
    scene = _walker_scene(n=10)
    s, _ = reset(scene, np.array([0]), P, goal=np.array([[1.05, 1.0]]))
    s, _ = step(scene, s, np.array([P.actions.keep]), P)
    assert s.done[0] and s.reason[0] == Reason.GOAL
    pos, t = s.pos.copy(), s.t.copy()
    for a in (0, 34, 17):
        s, obs = step(scene, s, np.array([a]), P)
        np.testing.assert_array_equal(s.pos, pos)
        np.testing.assert_array_equal(s.t, t)
        assert obs.at_goal[0] and s.reason[0] == Reason.GOAL


def test_timeout_at_horizon():
    scene = _walker_scene(n=21)  # T_p = 20 steps -> H_p = 30
    s, _ = reset(scene, np.array([0]), P, goal=np.array([[50.0, 50.0]]))
    assert s.horizon[0] == 30
    steps = 0
    while not s.done[0]:
        s, _ = step(scene, s, np.array([P.actions.index(3, 0)]), P)  # brake, never arrive
        steps += 1
    assert steps == 30 and s.reason[0] == Reason.TIMEOUT and not (s.at_goal[0] or s.collided[0])


def test_clipped_to_scene_bounds():
    scene = _walker_scene(n=30)
    xmin, ymin, xmax, ymax = scene.bounds
    s, _ = reset(scene, np.array([0]), P, heading=np.array([np.pi / 2]), speed=np.array([1.8]),
                 goal=np.array([[100.0, 100.0]]))
    for _ in range(200):
        s, _ = step(scene, s, np.array([P.actions.keep]), P)
    assert ymin <= s.pos[0, 1] <= ymax and xmin <= s.pos[0, 0] <= xmax


def test_batch_equals_single_and_deterministic():
    rng = np.random.default_rng(0)
    tracks = [straight_track(rng.uniform(0, 5, 2), rng.uniform(-1, 1, 2), int(rng.integers(20, 60)))
              for _ in range(12)]
    scene = scene_from_tracks(tracks, starts=rng.integers(0, 30, 12).tolist())
    cols = np.arange(12)
    acts = rng.integers(0, N_ACTIONS, (40, 12))

    def run(c):
        s, _ = reset(scene, c, P)
        for a in acts[:, c]:
            s, _ = step(scene, s, a, P)
        return s

    batch = run(cols)
    again = run(cols)
    np.testing.assert_array_equal(batch.pos, again.pos)
    for j in cols:
        single = run(np.array([j]))
        np.testing.assert_array_equal(single.pos[0], batch.pos[j])
        assert single.reason[0] == batch.reason[j] and single.contacts[0] == batch.contacts[j]


def test_bad_actions_and_columns():
    scene = _walker_scene()
    s, _ = reset(scene, np.array([0]), P)
    with pytest.raises(ValueError, match=r"\[0, 35\)"):
        step(scene, s, np.array([35]), P)
    with pytest.raises(ValueError, match=r"\[0, 35\)"):
        step(scene, s, np.array([-1]), P)
    with pytest.raises(ValueError, match="shape"):
        step(scene, s, np.array([1, 2]), P)
    with pytest.raises(ValueError, match="integers"):
        step(scene, s, np.array([1.5]), P)
    with pytest.raises(ValueError, match="columns"):
        reset(scene, np.array([5]), P)


def test_action_for_motion_picks_matching_action():
    scene = _walker_scene()
    s, _ = reset(scene, np.array([0, 0, 0]), P)
    want_h = np.deg2rad([0.0, 20.0, -90.0])
    a = action_for_motion(s, want_h, np.array([1.0, 1.0, 1.0]), P)
    assert a[0] == P.actions.keep
    assert a[1] % 7 == 5          # +20 deg
    assert a[2] % 7 == 0          # turn as hard right as allowed


def test_ground_truth_on_real_scene(real_scene_factory):
    scene = real_scene_factory("students003")
    cols = np.arange(scene.n_peds)
    s, _ = reset(scene, cols, P)
    max_err = np.zeros(scene.n_peds)
    while not s.done.all():
        s, _ = step_ground_truth(scene, s, P)
        f = np.clip(s.frame, scene.first, scene.last)
        err = np.linalg.norm(s.pos - scene.positions[f, cols], axis=1)
        max_err = np.maximum(max_err, np.where(s.done & (s.reason == Reason.GOAL), 0, err))
    assert max_err.max() < 1e-5
    assert (s.reason == Reason.GOAL).all()
