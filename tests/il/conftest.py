"""Fixtures of the imitation-learning tests: the tiny real training setup of the IRL tests (students003, first
8 pedestrians, risk features) and the straight-line tasks of the known-answer tests."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from socialnav.env.replay import EnvParams
from socialnav.features.core import make_feature_set
from tests.support import Setup, expert_of


@pytest.fixture(autouse=True, scope="session")
def one_torch_thread():
    """Like the train stage (train.num_threads: 1)."""
    torch.set_num_threads(1)


@pytest.fixture(scope="session")
def tiny(real_scene_factory, params) -> Setup:
    scene = real_scene_factory("students003")
    env = EnvParams.from_config(params.env, scene.fps)
    features = make_feature_set("risk", params.features, env)
    return Setup(scene, env, features, expert_of(scene, env, features, np.arange(8)))
