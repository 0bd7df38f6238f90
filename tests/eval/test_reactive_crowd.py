"""The reactive crowd's building block (socialnav.env.crowd): a walker heading straight at a standing agent goes
through it in replay and around it when it reacts, then rejoins its recorded path."""

from __future__ import annotations

import numpy as np

from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env.crowd import CrowdParams, ReactiveCrowd

R = 0.24          # r_a + r_p (params.yaml: 0.12 + 0.12 m)
DT = 1 / 25


def walk_past(scene, agents: np.ndarray, p: CrowdParams, frames: int):
    """Distances ``[frames, B]`` from each standing agent to the nearest pedestrian, replayed and as seen in the
    reactive crowd, and the largest offset ``[frames, B]``."""
    crowd = ReactiveCrowd.start(scene, len(agents))
    col = np.zeros(len(agents), np.int64)            # column 0 is the replaced pedestrian (far away)
    replay, react, offset = [], [], []
    for f in range(frames):
        frame = np.full(len(agents), f)
        pos, _, mask, off, _ = crowd.on_screen(scene, frame, col)
        for out, seen in ((replay, pos), (react, pos + off)):
            d = np.hypot(*(seen - agents[:, None]).transpose(2, 0, 1))
            out.append(np.where(mask, d, np.inf).min(axis=1))
        offset.append(np.where(mask, np.hypot(*off.transpose(2, 0, 1)), 0.0).max(axis=1))
        crowd.step(scene, frame, col, agents, DT, R, p)
    return np.array(replay), np.array(react), np.array(offset)


def test_a_walker_heading_at_a_standing_agent_goes_through_it_in_replay_and_around_it_when_reacting():
    n = 150                                          # 6 s: 3 m towards the agent at 1.2 m/s, then 4.2 m beyond
    scene = scene_from_tracks([np.tile([[50.0, 50.0]], (n, 1)), straight_track((3, 0), (-1.2, 0), n)])
    replay, react, offset = walk_past(scene, np.zeros((1, 2)), CrowdParams(), n)
    assert replay.min() < R                          # replay: straight through the agent's disc
    assert react.min() > R                           # reactive: never touches it
    assert offset.max() > 0.2 and offset[-1, 0] < 0.05   # stepped aside by more than a radius, then rejoined


def test_a_crowd_that_never_meets_the_agent_is_the_replay_and_episodes_are_independent():
    n = 100
    scene = scene_from_tracks([np.tile([[50.0, 50.0]], (n, 1)), straight_track((3, 0), (-1.2, 0), n)])
    agents = np.array([[0.0, 0.0], [0.0, 10.0]])     # the second agent stands 10 m off the walker's line
    both = walk_past(scene, agents, CrowdParams(), n)
    alone = walk_past(scene, agents[:1], CrowdParams(), n)
    assert (both[2][:, 1] == 0.0).all()              # exactly the recording: no reaction, no offset at all
    assert np.array_equal(both[1][:, 1], both[0][:, 1])
    np.testing.assert_array_equal(both[1][:, 0], alone[1][:, 0])   # the first episode as if alone
    far = CrowdParams(reaction_distance=0.1)         # reacting only inside contact distance is too late
    _, late, _ = walk_past(scene, agents[:1], far, n)
    assert late.min() < R


def _standing_agent_scene(walker: np.ndarray):
    """Column 0, the replaced pedestrian, walks away south (its goal is far); an agent that cannot move stands at
    the origin instead. Column 1 is the walker of the test."""
    n = len(walker)
    return scene_from_tracks([straight_track((0, 0), (0, -1.0), n), walker])


def _rollout(scene, crowd):
    from socialnav.config import Params
    from socialnav.control.registry import make_controller
    from socialnav.env.replay import EnvParams
    from socialnav.eval.rollout import rollout_scene

    p = Params()
    env = EnvParams.from_config(p.env, fps=25.0, v_max=1e-9)      # the agent cannot move
    ctrl = make_controller("keep_course", env, p.baselines, p.features)
    return rollout_scene(scene, np.array([0]), ctrl, env, p.features, method="keep_course", seed=0, dataset="d",
                         record_risk=False, crowd=crowd), env


def test_in_the_evaluation_rollout_the_walker_goes_round_a_standing_agent_only_when_the_crowd_reacts():
    from socialnav.eval.shared import shared_metrics

    scene = _standing_agent_scene(straight_track((3, 0), (-1.2, 0), 150))
    (replay,), env = _rollout(scene, None)
    (react,), _ = _rollout(scene, CrowdParams())
    assert np.abs(replay.pos).max() < 1e-6 and np.abs(react.pos).max() < 1e-6      # the agent stood still
    assert replay.in_contact.any() and replay.min_ped_dist.min() < R
    assert not react.in_contact.any() and react.min_ped_dist.min() > R
    m_replay = shared_metrics([replay], scene, env).iloc[0]
    m_react = shared_metrics([react], scene, env).iloc[0]
    assert m_replay["collided_by_pedestrian"] and not m_replay["collided_by_agent"]   # walked into, standing
    assert not m_react["collided_by_pedestrian"] and not m_react["collided_by_agent"]
    assert m_replay["min_ttc_s"] == 0.0 and m_react["min_ttc_s"] > 0.0


def test_a_reactive_crowd_nobody_meets_gives_the_replay_trace():
    scene = _standing_agent_scene(straight_track((3, 10), (-1.2, 0), 150))           # 10 m away throughout
    (replay,), _ = _rollout(scene, None)
    (react,), _ = _rollout(scene, CrowdParams())
    for field in ("frames", "pos", "heading", "speed", "in_contact", "min_ped_dist", "actions"):
        assert np.array_equal(getattr(replay, field), getattr(react, field)), field
    assert set(react.extras) == {"ttc", "agent_caused", "near"} and set(replay.extras) == {"near"}
    assert np.array_equal(replay.extras["near"], react.extras["near"]) and not replay.extras["near"].any()


def test_the_crowd_of_the_params():
    from socialnav.config import EvalConfig
    from socialnav.eval.evaluate import crowd_params

    assert crowd_params(EvalConfig()) is None                                    # replay is the default
    c = crowd_params(EvalConfig(crowd="reactive", crowd_reaction_distance=3.0, crowd_rejoin_time=0.5,
                                compare_crowds=["replay"]))
    assert (c.reaction_distance, c.rejoin_time) == (3.0, 0.5)
