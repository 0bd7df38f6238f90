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
        pos, _, mask, off = crowd.on_screen(scene, frame, col)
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
