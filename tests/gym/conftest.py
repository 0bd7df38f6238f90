"""Fixtures of the adapter tests: hand-built scenes with known outcomes, and a tiny real training setup.

The test modules skip themselves (``pytest.importorskip``) when the gym / sb3 extras are missing;
nothing here imports them.
"""

from __future__ import annotations

import numpy as np
import pytest

from socialnav.data.scene import Scene
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env.replay import EnvParams
from socialnav.features.core import make_feature_set
from tests.support import Setup, expert_of


@pytest.fixture(scope="session")
def outcomes_scene() -> Scene:
    """Six pedestrians, 76 frames each, with known outcomes for an agent that keeps course and speed.

    Columns 0, 1: walk 3.6 m along +x, 3 m apart (nobody near: they reach their goals).
    Columns 2, 3: head-on along y = 20 from x = 0 and x = 4.8 (each replacement collides with the other).
    Columns 4, 5: walk like 0, 1 at y = 10, 13 (an agent that brakes to a stop times out instead).
    """
    tracks = [straight_track([0.0, 3.0 * i], [1.2, 0.0], 76) for i in range(2)]
    tracks += [straight_track([0.0, 20.0], [1.2, 0.0], 76), straight_track([4.8, 20.0], [-1.2, 0.0], 76)]
    tracks += [straight_track([0.0, 10.0 + 3.0 * i], [1.2, 0.0], 76) for i in range(2)]
    return scene_from_tracks(tracks)


@pytest.fixture(scope="session")
def tiny(real_scene_factory, params) -> Setup:
    """students003, its first 6 pedestrians, risk features (as the train stage would see them); overrides the
    shared 8-pedestrian one."""
    scene = real_scene_factory("students003")
    env = EnvParams.from_config(params.env, scene.fps)
    features = make_feature_set("risk", params.features, env)
    cols = np.arange(6)
    return Setup(scene, env, features, expert_of(scene, env, features, cols))

