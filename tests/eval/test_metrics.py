"""Metric known answers on hand-made traces, and drift of the ground-truth replay."""

from __future__ import annotations

import numpy as np
import pytest

from socialnav.config import Params
from socialnav.control.registry import make_controller
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env.replay import EnvParams, Reason, contact_starts
from socialnav.eval.metrics import OUTCOMES, episode_metrics
from socialnav.eval.outcome import outcome
from socialnav.eval.rollout import drift, segment_starts
from socialnav.eval.trace import EpisodeTrace

PARAMS = Params()
ENV = EnvParams.from_config(PARAMS.env, fps=25.0)
RADII = (PARAMS.eval.intimate, PARAMS.eval.personal)   # 0.45 m, 1.2 m


def trace(heading, pos=None, contact=None, min_d=None, reason=Reason.GOAL, goal=None):
    heading = np.deg2rad(np.asarray(heading, np.float64))
    n = heading.size - 1
    if pos is None:
        pos = np.stack([np.arange(n + 1) * 0.04, np.zeros(n + 1)], axis=1)
    goal = pos[-1] if goal is None else np.asarray(goal, np.float64)
    return EpisodeTrace(
        method="m", seed=0, dataset="d", scene="s", ped_id=1, col=0, frames=np.arange(n + 1), pos=pos,
        heading=heading, speed=np.ones(n + 1), goal=goal, actions=np.full(n, 17),
        in_contact=np.zeros(n + 1, bool) if contact is None else np.asarray(contact, bool),
        min_ped_dist=np.full(n + 1, np.inf) if min_d is None else np.asarray(min_d, np.float64),
        reason=int(reason), horizon=2 * n)


def test_straight_path_has_no_orientation_change_and_ratio_one():
    m = episode_metrics([trace(np.zeros(11))], ENV.dt, *RADII).iloc[0]
    assert m["orientation_change_deg"] == 0.0 and m["orientation_total_deg"] == 0.0
    assert m["path_length"] == pytest.approx(0.4) and m["path_length_ratio"] == pytest.approx(1.0)
    assert m["time_to_goal_s"] == pytest.approx(10 * ENV.dt) and m["outcome"] == "success"
    assert m["min_ped_distance"] == np.inf and m["intimate_fraction"] == 0.0


def test_turns_are_wrapped():
    left = episode_metrics([trace([0, 0, 10, 10, 10])], ENV.dt, *RADII).iloc[0]
    assert left["orientation_total_deg"] == pytest.approx(10.0)
    assert left["orientation_change_deg"] == pytest.approx(10.0 / 4)
    across = episode_metrics([trace([175, -175, -175])], ENV.dt, *RADII).iloc[0]   # +10° through ±180°, not 350°
    assert across["orientation_total_deg"] == pytest.approx(10.0)
    zigzag = episode_metrics([trace([0, 10, 0, -10])], ENV.dt, *RADII).iloc[0]
    assert zigzag["orientation_total_deg"] == pytest.approx(30.0)


def test_contact_events_and_outcomes():
    touching = [False, True, True, True, False, False]
    rows = episode_metrics([
        trace(np.zeros(6), contact=touching),                                 # one event over three frames
        trace(np.zeros(6), contact=[True, True, False, True, True, False]),   # at reset + once more
        trace(np.zeros(6), contact=touching, reason=Reason.TIMEOUT),
        trace(np.zeros(6), reason=Reason.TIMEOUT),
    ], ENV.dt, *RADII)
    assert rows["collisions"].tolist() == [1, 2, 1, 0]
    assert rows["outcome"].tolist() == ["goal_after_collision", "goal_after_collision", "collision", "timeout"]
    assert set(rows["outcome"]) <= set(OUTCOMES)
    assert rows["success"].tolist() == [False] * 4 and rows["goal_reached"].tolist() == [True, True, False, False]
    assert rows["timeout"].tolist() == [False, False, True, True]
    assert np.isnan(rows["time_to_goal_s"].iloc[2])


def test_space_fractions_and_min_distance():
    m = episode_metrics([trace(np.zeros(4), min_d=[2.0, 1.0, 0.4, 0.3])], ENV.dt, *RADII).iloc[0]
    assert m["min_ped_distance"] == pytest.approx(0.3)
    assert m["intimate_fraction"] == pytest.approx(0.5) and m["personal_fraction"] == pytest.approx(0.75)


def test_metrics_are_per_episode_in_a_batch():
    a, b = trace(np.zeros(11)), trace([0, 0, 10, 10, 10])
    both = episode_metrics([a, b], ENV.dt, *RADII)
    alone = [episode_metrics([t], ENV.dt, *RADII).iloc[0] for t in (a, b)]
    for i, row in enumerate(alone):
        assert both["orientation_total_deg"].iloc[i] == pytest.approx(row["orientation_total_deg"])
        assert both["path_length"].iloc[i] == pytest.approx(row["path_length"])


def test_segment_starts():
    scene = scene_from_tracks([straight_track((0, 0), (1, 0), 26), straight_track((0, 1), (1, 0), 9)], [3, 0])
    ep, start = segment_starts(scene, np.array([0, 1]), 10)
    assert ep.tolist() == [0, 0] and start.tolist() == [3, 13]   # 25 steps: two complete segments, none for 8


def test_ground_truth_has_zero_drift(real_scene_factory):
    scene = real_scene_factory("students001")
    cols = np.arange(25)
    gt = make_controller("ground_truth", ENV, PARAMS.baselines, PARAMS.features)
    for s in PARAMS.eval.drift_segments:
        d = drift(scene, cols, gt, ENV, s)
        ok = d.segments > 0
        assert ok.any()
        np.testing.assert_allclose(d.mean[ok], 0.0, atol=1e-6)
        np.testing.assert_allclose(d.accumulated[ok], 0.0, atol=1e-5)
        assert np.isnan(d.mean[~ok]).all()


def test_drift_of_a_straight_walker():
    # Keep course follows a constant-velocity pedestrian exactly; standing still drifts by the mean distance walked.
    scene = scene_from_tracks([straight_track((0, 0), (1, 0), 51), np.tile([[5.0, 5.0]], (51, 1))])
    kc = drift(scene, np.array([0]), make_controller("keep_course", ENV, PARAMS.baselines, PARAMS.features), ENV, 25)
    assert kc.segments[0] == 2 and kc.mean[0] == pytest.approx(0.0, abs=1e-5)
    env_rest = EnvParams.from_config(PARAMS.env, fps=25.0, v_max=1e-9)  # speed capped to ~0: the agent cannot move
    still = drift(scene, np.array([0]), make_controller("keep_course", env_rest, PARAMS.baselines, PARAMS.features),
                  env_rest, 25)
    # mean over t = 1..25 of t·0.04 m = 0.52 m, per segment; accumulated over 2 segments.
    assert still.mean[0] == pytest.approx(0.52, abs=1e-4) and still.accumulated[0] == pytest.approx(1.04, abs=2e-4)


def test_outcome_vocabulary_is_exhaustive_and_exclusive():
    goal = np.array([True, True, False, False])
    collided = np.array([False, True, True, False])
    assert outcome(goal, collided).tolist() == list(OUTCOMES)
    assert str(outcome(True, False)) == "success"


def test_contact_starts_are_rising_edges():
    c = np.array([True, True, False, True, False, False, True])
    assert np.flatnonzero(contact_starts(c)).tolist() == [0, 3, 6]        # a contact at the reset state counts
    # Batched form (the environment's): this step's contact against the previous step's.
    assert contact_starts(np.array([True, True, False]), np.array([False, True, True])).tolist() == [True, False,
                                                                                                     False]


@pytest.mark.parametrize(("field", "value", "message"), [
    ("frames", np.arange(4), r"frames: expected shape \(6,\), got \(4,\)"),
    ("frames", np.arange(6.0), "frames: expected integer values, got dtype float64"),
    ("pos", np.zeros((6, 3)), r"pos: expected shape \(6, 2\), got \(6, 3\)"),
    ("heading", np.zeros(5), r"heading: expected shape \(6,\)"),
    ("speed", np.zeros(6, int), "speed: expected float values"),
    ("goal", np.zeros(3), r"goal: expected shape \(2,\), got \(3,\)"),
    ("actions", np.zeros((5, 1), int), r"actions: expected shape \(n,\)"),
    ("actions", np.zeros(5), "actions: expected integer values"),
    ("in_contact", np.zeros(6), "in_contact: expected bool values"),
    ("min_ped_dist", np.zeros(7), r"min_ped_dist: expected shape \(6,\)"),
    ("risk_levels", np.zeros((6, 8), np.int8), r"risk_levels: expected shape \(6, 16\), got \(6, 8\)"),
    ("risk_levels", np.zeros((6, 16)), "risk_levels: expected integer values"),
    ("reward", np.zeros(5, np.float32), r"reward: expected shape \(6,\), got \(5,\)"),
    ("reason", 7, r"reason: expected a Reason \(0 RUNNING, 1 GOAL, 2 COLLISION, 3 TIMEOUT\), got 7"),
    ("horizon", 0, "horizon: expected H_p >= 1"),
    ("pos", [[0.0, 0.0]] * 6, "pos: expected a numpy array, got list"),
])
def test_episode_trace_validates_every_field(field, value, message):
    good = trace(np.zeros(6))
    EpisodeTrace(**{**good.__dict__, "risk_levels": np.zeros((6, 16), np.int8), "reward": np.zeros(6, np.float32)})
    with pytest.raises(ValueError, match=f"EpisodeTrace.{message}"):
        EpisodeTrace(**{**good.__dict__, field: value})


def test_learned_reward_at_high_and_low_risk_states():
    # States 1 and 2 have a high-risk bin (level 0); the reward is 0, 1, 2, 5: high 1.5, low (0 + 5) / 2.
    from dataclasses import replace

    levels = np.full((4, 16), 2, np.int8)
    levels[1, 3] = 0
    levels[2, 15] = 0
    levels[3, 0] = 1                      # medium is not high
    with_reward = replace(trace(np.zeros(4)), risk_levels=levels, reward=np.array([0, 1, 2, 5], np.float32))
    quiet = replace(with_reward, risk_levels=np.full((4, 16), 2, np.int8))
    m = episode_metrics([with_reward, quiet, trace(np.zeros(4))], ENV.dt, *RADII)
    assert m["reward_high_risk"].iloc[0] == pytest.approx(1.5) and m["reward_low_risk"].iloc[0] == pytest.approx(2.5)
    assert np.isnan(m["reward_high_risk"].iloc[1]) and m["reward_low_risk"].iloc[1] == pytest.approx(2.0)
    assert m[["reward_high_risk", "reward_low_risk"]].iloc[2].isna().all()      # no learned reward


@pytest.mark.parametrize("method", ["irl_risk", "potential_field_k10"])
def test_drift_skips_the_held_frames_of_a_scheduled_controller_with_the_same_numbers(real_scene_factory, method):
    # Drift steps a controller that decides every k frames decision by decision (held positions in closed
    # form, one observation per decision); frame by frame gives bit-identical drift.
    import torch

    from socialnav.control.learned import LearnedPolicy
    from socialnav.features.core import make_feature_set
    from socialnav.rl.networks import PolicyNet

    scene = real_scene_factory("crowds_zara02")
    # The fixed schedule (env.decide_on: interval): with risk events the held frames are not known in advance.
    env = EnvParams.from_config(PARAMS.env.model_copy(update={"decide_on": "interval"}), fps=scene.fps)
    cols = np.arange(0, scene.n_peds, 3)

    def controller(per_frame: bool):
        if method == "irl_risk":
            fs = make_feature_set("risk", PARAMS.features, env)
            c = LearnedPolicy(env, method, PolicyNet(fs.dim, 32, generator=torch.Generator().manual_seed(1)), fs)
        else:
            c = make_controller(method, env, PARAMS.baselines, PARAMS.features)
        assert c.hold_frames == 10
        if per_frame:
            c.__class__ = type("PerFrame", (type(c),), {"hold_frames": property(lambda self: None)})
        return c

    for segment in (10, 25, 50):
        fast, slow = (drift(scene, cols, controller(per_frame), env, segment) for per_frame in (False, True))
        assert np.array_equal(fast.mean, slow.mean, equal_nan=True)
        assert np.array_equal(fast.accumulated, slow.accumulated, equal_nan=True) and np.isfinite(fast.mean).any()


def test_failure_metrics_take_the_first_contact_or_the_last_state():
    from socialnav.eval.metrics import FAILURE_COLUMNS, failure_metrics

    collided = trace(np.zeros(4), contact=[False, False, True, True])      # first contact at state 2
    collided.extras["near"] = np.array([0, 1, 3, 2], np.int16)
    timed_out = trace(np.zeros(3), reason=Reason.TIMEOUT, goal=(3.0, 4.08))   # ends at (0.08, 0): 5 m left
    timed_out.extras["near"] = np.array([0, 0, 1], np.int16)
    f = failure_metrics([collided, timed_out])
    assert list(f.columns) == list(FAILURE_COLUMNS)
    assert f["end_density"].tolist() == [3.0, 1.0]
    assert f["end_goal_distance"].tolist() == pytest.approx([0.0, np.hypot(3.0 - 0.08, 4.08)])
    del timed_out.extras["near"]                                     # a trace without the counts: NaN, not a guess
    assert np.isnan(failure_metrics([collided, timed_out])["end_density"]).all()
    assert failure_metrics([]).empty


def test_a_rollout_counts_the_pedestrians_within_r2(tiny):
    from socialnav.config import FeaturesConfig
    from socialnav.control.baselines import StraightToGoal
    from socialnav.eval.rollout import rollout_scene

    scene, env = tiny.scene, tiny.env
    traces = rollout_scene(scene, np.arange(3), StraightToGoal(env), env, FeaturesConfig(), method="straight_to_goal",
                           seed=0, dataset="d")
    for tr in traces:
        near = tr.extras["near"]
        assert near.shape == (tr.n_steps + 1,) and (near >= 0).all()
        assert ((near > 0) <= (tr.min_ped_dist < FeaturesConfig().r2)).all()    # a count only where one is near
        assert ((tr.min_ped_dist < FeaturesConfig().r2 - 1e-6) <= (near > 0)).all()
