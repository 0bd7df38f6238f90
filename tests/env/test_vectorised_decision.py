"""The vectorised decision step is bit-identical to k one-frame steps (tests/env/reference_loop.py).

Every field of the state and of the observation is compared with ``np.array_equal`` (dtypes too),
after every decision of long random-action rollouts: on the real students003 and zara01 scenes
(pedestrians entering and leaving inside intervals, contacts, goals, timeouts, the scene's end),
with and without collisions ending episodes, for several k, and for the ground-truth replay.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from socialnav.config import EnvConfig
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env import replay
from socialnav.env.replay import EnvParams, EnvState, Observation, Reason, reset
from tests.env import reference_loop


def assert_same(a: tuple[EnvState, Observation], b: tuple[EnvState, Observation], where: str) -> None:
    for x, y in zip(a, b):
        for f in fields(x):
            u, v = getattr(x, f.name), getattr(y, f.name)
            assert u.dtype == v.dtype and u.shape == v.shape, (where, f.name, u.dtype, v.dtype, u.shape, v.shape)
            assert np.array_equal(u, v), (where, f.name, np.flatnonzero((u != v).reshape(len(u), -1).any(1))[:5])


def run_both(scene, params, decisions, *, toc=None, ground_truth=False, seed=0, cols=None, reset_kw=None):
    """Roll both implementations side by side from the same reset; returns the reasons seen and the decisions run."""
    rng = np.random.default_rng(seed)
    cols = np.arange(scene.n_peds) if cols is None else cols
    s, _ = reset(scene, cols, params, **(reset_kw or {}))
    ref = s
    reasons = set()
    for d in range(decisions):
        if ground_truth:
            new = replay.step_ground_truth_decision(scene, s, params)
            old = reference_loop.step_ground_truth_decision(scene, ref, params)
        else:
            a = rng.integers(0, 35, s.batch)
            new = replay.step_decision(scene, s, a, params, toc)
            old = reference_loop.step_decision(scene, ref, a, params, toc)
        assert_same(new, old, f"decision {d}")
        s, ref = new[0], old[0]
        reasons |= set(np.unique(s.reason).tolist())
        if s.done.all():
            break
    return reasons, s


@pytest.fixture(scope="module")
def students003(real_scene_factory):
    return real_scene_factory("students003")


@pytest.mark.parametrize("k", [1, 3, 10])
@pytest.mark.parametrize("toc", [True, False])
def test_random_actions_on_students003(students003, k, toc):
    params = EnvParams.from_config(EnvConfig(control_every=k), fps=students003.fps)
    reasons, s = run_both(students003, params, decisions=600 // k, toc=toc, seed=k)
    # The rollout went through every way an episode ends (inside intervals, since k divides no horizon).
    assert {Reason.GOAL, Reason.TIMEOUT} <= reasons
    assert (Reason.COLLISION in reasons) == toc
    assert s.contacts.sum() > 0


def test_one_frame_step_is_the_old_step(students003):
    params = EnvParams.from_config(EnvConfig(control_every=1), fps=students003.fps)
    rng = np.random.default_rng(3)
    s, _ = reset(students003, np.arange(students003.n_peds), params)
    ref = s
    for t in range(200):
        a = rng.integers(0, 35, s.batch)
        new, old = replay.step(students003, s, a, params), reference_loop.step(students003, ref, a, params)
        assert_same(new, old, f"step {t}")
        s, ref = new[0], old[0]


@pytest.mark.parametrize("k", [1, 4, 10])
def test_ground_truth_decisions(students003, k, real_scene_factory):
    params = EnvParams.from_config(EnvConfig(control_every=k), fps=students003.fps)
    reasons, _ = run_both(students003, params, decisions=3000 // k, ground_truth=True)
    assert Reason.GOAL in reasons
    zara = real_scene_factory("crowds_zara01")
    run_both(zara, params, decisions=1000 // k, ground_truth=True)


def test_zara_with_episodes_that_start_mid_scene(real_scene_factory):
    zara = real_scene_factory("crowds_zara01")
    params = EnvParams.from_config(EnvConfig(control_every=10), fps=zara.fps)
    reasons, _ = run_both(zara, params, decisions=200, toc=True, seed=7)
    assert Reason.COLLISION in reasons


def test_edge_cases_on_a_hand_built_scene():
    # The agent walks into a wall of the scene bounds (clipped every frame), a pedestrian appears beside it
    # inside an interval, another one stands still (the ground truth holds its heading), and the scene ends
    # before the horizon (frames past the end hold nobody).
    walker = straight_track((9.0, 0.0), (1.5, 0.0), 8)               # the bounds are x <= 10 (the corners)
    entering = straight_track((9.9, 0.1), (0.0, 0.0), 30)            # appears at frame 13, beside the wall
    standing = np.tile([[0.0, 5.0]], (80, 1))
    corners = [np.tile([[-10.0, -10.0]], (80, 1)), np.tile([[10.0, 10.0]], (80, 1))]
    scene = scene_from_tracks([walker, entering, standing] + corners, starts=[0, 13, 0, 0, 0])
    cols = np.array([0, 1, 2, 0, 2])
    far = {"horizon": np.full(5, 100), "goal": np.tile([[0.0, -9.0]], (5, 1))}
    for k in (1, 7, 10):
        params = EnvParams.from_config(EnvConfig(control_every=k), fps=scene.fps)
        for toc in (True, False):
            for seed in range(5):
                run_both(scene, params, decisions=30, toc=toc, seed=seed, cols=cols, reset_kw=far)
        run_both(scene, params, decisions=30, ground_truth=True, cols=cols)
    # Keep course into the wall: the agent stops at x = 10 and touches the pedestrian that appears there.
    params = EnvParams.from_config(EnvConfig(control_every=10), fps=scene.fps)
    s, _ = reset(scene, np.array([0]), params, horizon=np.array([100]), goal=np.array([[0.0, -9.0]]))
    keep = np.array([params.actions.keep])
    for _ in range(3):
        s, _ = replay.step_decision(scene, s, keep, params, terminate_on_collision=False)
    assert s.pos[0, 0] == 10.0 and s.contacts[0] == 1 and s.in_contact[0]


def test_episodes_that_ended_before_the_step_do_not_move(students003):
    params = EnvParams.from_config(EnvConfig(control_every=10), fps=students003.fps)
    cols = np.arange(40)
    s, _ = reset(students003, cols, params, horizon=np.where(cols % 2 == 0, 3, 500))
    rng = np.random.default_rng(0)
    s, _ = replay.step_decision(students003, s, rng.integers(0, 35, 40), params)
    assert s.done[::2].all() and (s.t[::2] == 3).all()
    run_both(students003, params, decisions=5, cols=cols, reset_kw={"horizon": np.where(cols % 2 == 0, 3, 500)})


@pytest.mark.parametrize("rule", ["new_high", "any_change"])
def test_event_triggered_decisions_end_where_the_risk_changes(students003, rule):
    # env.decide_on: the vectorised step ends a decision at the first held frame whose risk levels fire the
    # rule (risk_block on that frame's observation), exactly as frame-by-frame steps do.
    from socialnav.config import FeaturesConfig
    from socialnav.features.core import RiskEvents

    params = EnvParams.from_config(EnvConfig(control_every=10, decide_on=rule), fps=students003.fps)
    events = RiskEvents(rule, FeaturesConfig())
    rng = np.random.default_rng(11)
    cols = np.arange(0, students003.n_peds, 5)                     # 86 episodes, each checked on its own
    s, _ = reset(students003, cols, params)
    short = 0
    for d in range(12):
        a = rng.integers(0, 35, s.batch)
        new = replay.step_decision(students003, s, a, params, True, events)
        old = reference_loop.step_decision_with_events(students003, s, a, params, True, events)
        assert_same(new, old, f"decision {d}")
        short += int(((new[0].t - s.t < 10) & ~new[0].done).sum())     # ended early by an event, not terminal
        if new[0].done.all():
            break
        s, _ = replay.take(students003, new[0], np.flatnonzero(~new[0].done))
    assert short > 0


def test_events_in_ground_truth_decisions(students003):
    from socialnav.config import FeaturesConfig
    from socialnav.features.core import RiskEvents

    params = EnvParams.from_config(EnvConfig(control_every=10, decide_on="any_change"), fps=students003.fps)
    events = RiskEvents("any_change", FeaturesConfig())
    s, _ = reset(students003, np.arange(students003.n_peds), params)
    plain = replay.step_ground_truth_decision(students003, s, params)[0]
    early = replay.step_ground_truth_decision(students003, s, params, events)[0]
    assert (early.t <= plain.t).all() and (early.t < plain.t).any()
    ended = early.t < plain.t
    np.testing.assert_array_equal(early.pos[~ended], plain.pos[~ended])
