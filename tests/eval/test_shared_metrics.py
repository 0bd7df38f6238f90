"""Known answers of the shared metrics and of the blame rule (socialnav.eval.shared), on hand-built scenes."""

from __future__ import annotations

import numpy as np
import pytest

from socialnav.config import Params
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env.replay import EnvParams, Reason
from socialnav.eval.shared import COL_II_DISTANCE, SHARED_COLUMNS, blame, shared_metrics, time_to_collision
from socialnav.eval.trace import EpisodeTrace

PARAMS = Params()
ENV = EnvParams.from_config(PARAMS.env, fps=25.0)
R = ENV.agent_radius + ENV.ped_radius          # 0.24 m: contact below this centre distance
FPS = 25.0


def scene_with(ped_track: np.ndarray, n: int):
    """Column 0 is the replaced pedestrian (far away, never a neighbour); column 1 the pedestrian of the test."""
    return scene_from_tracks([np.tile([[50.0, 50.0]], (n, 1)), ped_track])


def agent_trace(scene, pos, vel, reason=Reason.GOAL, goal=None, col=0) -> EpisodeTrace:
    """The agent at ``pos [n, 2]`` with velocity ``vel [n, 2]`` at frames 0 … n − 1 of ``scene``; contacts and the
    nearest distance from the scene's pedestrians, as the environment computes them (float32)."""
    pos, vel = np.asarray(pos, np.float64), np.asarray(vel, np.float64)
    n = len(pos)
    present = scene.frame_slots_padded[:n]
    mask = (present >= 0) & (present != col)
    rel = scene.frame_pos[:n] - pos.astype(np.float32)[:, None]
    d2 = np.where(mask, (rel ** 2).sum(axis=2), np.float32(np.inf))
    return EpisodeTrace(
        method="m", seed=0, dataset="d", scene=scene.name, ped_id=int(scene.ped_ids[col]), col=col,
        frames=np.arange(n), pos=pos, heading=np.arctan2(vel[:, 1], vel[:, 0]), speed=np.hypot(*vel.T),
        goal=pos[-1] if goal is None else np.asarray(goal, np.float64), actions=np.full(n - 1, 17),
        in_contact=(d2 < R * R).any(axis=1), min_ped_dist=np.sqrt(d2.min(axis=1)), reason=int(reason), horizon=2 * n)


def walk(start, velocity, n):
    return straight_track(start, velocity, n), np.tile(np.asarray(velocity, np.float64), (n, 1))


def episode(agent_start, agent_vel, ped_start, ped_vel, n=50):
    scene = scene_with(straight_track(ped_start, ped_vel, n), n)
    pos, vel = walk(agent_start, agent_vel, n)
    tr = agent_trace(scene, pos, vel)
    return shared_metrics([tr], scene, ENV).iloc[0], tr


@pytest.mark.parametrize(("agent", "ped", "agent_caused"), [
    (((0, 0), (1.0, 0)), ((1, 0), (0.5, 0)), True),      # rear-end: the agent runs into someone walking ahead
    (((1, 0), (0.5, 0)), ((0, 0), (1.0, 0)), False),     # rear-end: someone runs into the agent from behind
    (((0, 0), (1.0, 0)), ((2, 0), (-0.5, 0)), True),     # head-on, the agent closing faster
    (((0, 0), (0.5, 0)), ((2, 0), (-1.0, 0)), False),    # head-on, the pedestrian closing faster
    (((0, 0), (0.0, 0)), ((1, 0), (-1.0, 0)), False),    # the agent standing still is walked into
    (((0, 0), (0.05, 0)), ((0.3, 0), (0.0, 0)), False),  # creeping at 0.05 m/s < 0.1 m/s into a standing person
    (((0, 0), (1.0, 0)), ((0.6, 0.15), (0.0, 0)), True),  # walking into someone standing, off-centre
])
def test_blame_of_one_contact(agent, ped, agent_caused):
    m, tr = episode(*agent, *ped)
    assert tr.in_contact.any() and not tr.in_contact[0]
    assert m["collided_by_agent"] == agent_caused and m["collided_by_pedestrian"] == (not agent_caused)


def test_no_contact_blames_nobody_and_two_events_can_blame_both():
    m, tr = episode((0, 0), (1.0, 0), (0, 1), (1.0, 0))          # side by side 1 m apart
    assert not tr.in_contact.any() and not m["collided_by_agent"] and not m["collided_by_pedestrian"]
    # The agent overtakes a slow walker (its fault), stops ahead of it, and the walker runs into it (the walker's).
    n = 100
    ped = straight_track((0.5, 0), (0.3, 0), n)
    x = np.concatenate([np.arange(40) * 0.04, np.full(n - 40, 39 * 0.04)])
    v = np.concatenate([np.full(40, 1.0), np.zeros(n - 40)])
    scene = scene_with(ped, n)
    tr = agent_trace(scene, np.stack([x, np.zeros(n)], 1), np.stack([v, np.zeros(n)], 1))
    starts = np.flatnonzero(tr.in_contact[1:] & ~tr.in_contact[:-1])
    assert starts.size == 2
    m = shared_metrics([tr], scene, ENV).iloc[0]
    assert m["collided_by_agent"] and m["collided_by_pedestrian"]


def test_blame_picks_the_nearest_pedestrian():
    # Two pedestrians in contact at once: the nearer one (standing, walked into) decides, not the one closing fast.
    agent_pos, agent_vel = np.zeros((1, 2)), np.array([[1.0, 0.0]])
    ped_pos = np.array([[[0.1, 0.0], [0.0, -0.2]]], np.float32)
    ped_vel = np.array([[[0.0, 0.0], [0.0, 2.0]]], np.float32)
    caused, partner = blame(agent_pos, agent_vel, ped_pos, ped_vel, np.ones((1, 2), bool))
    assert caused.tolist() == [True] and partner.tolist() == [0]
    caused, partner = blame(agent_pos, agent_vel, ped_pos, ped_vel, np.array([[False, True]]))
    assert caused.tolist() == [False] and partner.tolist() == [1]   # the first one masked: the second closes faster


def test_time_to_collision_known_answers():
    # Head on, 10 m apart, 1 m/s each: the discs touch after (10 − R) / 2 s.
    assert time_to_collision(np.array([10.0, 0]), np.array([-2.0, 0]), R) == pytest.approx((10 - R) / 2)
    # Overlapping now: 0. Moving apart, or passing wider than R: never (inf).
    assert time_to_collision(np.array([0.1, 0]), np.array([5.0, 0]), R) == 0.0
    assert time_to_collision(np.array([10.0, 0]), np.array([2.0, 0]), R) == np.inf
    assert time_to_collision(np.array([10.0, 0.3]), np.array([-2.0, 0]), R) == np.inf
    # Passing at a lateral offset y < R: contact when the along-track gap is sqrt(R² − y²).
    y = 0.1
    assert time_to_collision(np.array([10.0, y]), np.array([-2.0, 0]), R) == pytest.approx(
        (10 - np.sqrt(R * R - y * y)) / 2)
    assert time_to_collision(np.array([3.0, 0]), np.zeros(2), R) == np.inf    # same velocity


def test_min_time_to_collision_of_an_episode():
    # Two walkers head on at 1 m/s from 10 m: three frames, the last 10 − 2·2·0.04 m apart, the smallest TTC.
    m, _ = episode((0, 0), (1.0, 0), (10, 0), (-1.0, 0), n=3)
    assert m["min_ttc_s"] == pytest.approx((10 - 4 * 0.04 - R) / 2, rel=1e-6)   # float32 scene positions
    m, _ = episode((0, 0), (1.0, 0), (10, 1.0), (-1.0, 0), n=3)                  # passing 1 m apart: no conflict
    assert np.isnan(m["min_ttc_s"])


@pytest.mark.parametrize(("offset", "col_ii", "contact"), [(0.15, True, True), (0.22, False, True),
                                                           (0.3, False, False)])
def test_col_ii_of_two_discs_passing_at_a_known_distance(offset, col_ii, contact):
    # Head on at 1 m/s, crossing at frame 25 (x = 1 m) at a lateral offset: closest centre distance = offset.
    m, tr = episode((0, 0), (1.0, 0), (2, offset), (-1.0, 0))
    assert tr.min_ped_dist.min() == pytest.approx(offset, abs=1e-6)
    assert m["col_ii"] == col_ii and tr.in_contact.any() == contact
    assert COL_II_DISTANCE == 0.2


def test_spl_of_a_straight_walk_and_a_detour():
    scene = scene_with(np.tile([[40.0, 40.0]], (200, 1)), 200)
    pos, vel = walk((0, 0), (1.0, 0), 51)                                      # 2 m in a straight line to the goal
    straight = agent_trace(scene, pos, vel)
    timeout = agent_trace(scene, pos, vel, reason=Reason.TIMEOUT, goal=(3.0, 0.0))
    east, north = np.arange(76) * 0.04, np.arange(1, 101) * 0.04              # 3 m east, then 4 m north
    detour_pos = np.concatenate([np.stack([east, np.zeros(76)], 1), np.stack([np.full(100, 3.0), north], 1)])
    detour_vel = np.concatenate([np.tile([1.0, 0], (76, 1)), np.tile([0, 1.0], (100, 1))])
    detour = agent_trace(scene, detour_pos, detour_vel)
    m = shared_metrics([straight, timeout, detour], scene, ENV)
    assert m["spl"].iloc[0] == pytest.approx(1.0) and m["spl"].iloc[1] == 0.0
    assert m["spl"].iloc[2] == pytest.approx(5.0 / 7.0)                        # ℓ = 5 m over a 7 m path
    m, tr = episode((0, 0), (1.0, 0), (1, 0), (0.5, 0))                        # reaches its goal after a contact
    assert tr.in_contact.any() and m["spl"] == 0.0


def test_jerk_of_constant_velocity_and_of_a_cubic():
    scene = scene_with(np.tile([[40.0, 40.0]], (30, 1)), 30)
    pos, vel = walk((0, 0), (1.0, 0), 30)
    t = np.arange(30) / FPS
    cubic = np.stack([2.0 * t ** 3 / 6, np.zeros(30)], 1)                    # constant jerk 2 m/s³
    short = agent_trace(scene, pos[:3], vel[:3])                               # 3 states: no third difference
    m = shared_metrics([agent_trace(scene, pos, vel), agent_trace(scene, cubic, np.gradient(cubic, axis=0) * FPS),
                        short], scene, ENV)
    assert m["jerk_mean"].iloc[0] == pytest.approx(0.0, abs=1e-6)
    assert m["jerk_mean"].iloc[1] == pytest.approx(2.0, rel=1e-6)
    assert np.isnan(m["jerk_mean"].iloc[2])


def test_shared_metrics_are_per_episode_in_a_batch():
    n = 50
    scene = scene_from_tracks([np.tile([[50.0, 50.0]], (n, 1)), straight_track((1, 0), (0.5, 0), n),
                               straight_track((2, 3), (-1.0, 0), n)])
    a = agent_trace(scene, *walk((0, 0), (1.0, 0), n))                      # rear-ends column 1
    b = agent_trace(scene, *walk((0, 3), (0.3, 0), n), col=0)               # met head on by column 2
    c = agent_trace(scene, *walk((0, 6), (1.0, 0), 20))                      # alone
    both = shared_metrics([a, b, c], scene, ENV)
    assert list(both.columns) == list(SHARED_COLUMNS) and len(both) == 3
    for i, tr in enumerate((a, b, c)):
        alone = shared_metrics([tr], scene, ENV).iloc[0]
        for col in SHARED_COLUMNS:
            assert both[col].iloc[i] == alone[col] or (np.isnan(alone[col]) and np.isnan(both[col].iloc[i])), col
    assert both["collided_by_agent"].tolist() == [True, False, False]
    assert both["collided_by_pedestrian"].tolist() == [False, True, False]


def test_traces_of_another_scene_are_refused():
    scene = scene_with(np.tile([[40.0, 40.0]], (5, 1)), 5)
    tr = agent_trace(scene, *walk((0, 0), (1.0, 0), 5))
    other = scene_from_tracks([np.zeros((5, 2))], name="elsewhere")
    with pytest.raises(ValueError, match="every trace must be of scene 'elsewhere'"):
        shared_metrics([tr], other, ENV)
