"""Known answer for IRL, not only RL: MEDIRL learns to walk to the goal from straight-line demonstrations.

Sixteen pedestrians, one at a time (nobody else on screen), each walk 3.6 m in a straight line at
1.2 m/s from the same point in 16 directions. The agent starts at rest facing its goal
(``init_motion: rest``) and decides every 10 frames; it must learn, from the demonstrations
alone, to accelerate to walking speed and hold its course. ``risk_ext`` carries the agent's
own speed; the paper's 66-dim ``risk`` set does not, so for it standing still facing the goal
has exactly the features of walking there (docs/results.md, "Ablations": with ``risk`` this test fails).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from socialnav.config import EnvConfig, FeaturesConfig, IrlConfig, RlConfig
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.demos.expert import ExpertData
from socialnav.demos.svf import collect_states
from socialnav.env.replay import EnvParams, Reason
from socialnav.features.core import make_feature_set
from socialnav.irl.medirl import Medirl

N = 16


def _setup():
    angles = np.linspace(0.0, 2 * np.pi, N, endpoint=False)
    tracks = [straight_track([5.0, 5.0], [1.2 * np.cos(a), 1.2 * np.sin(a)], 76) for a in angles]
    scene = scene_from_tracks(tracks, [200 * j for j in range(N)])      # never two on screen at once
    env = EnvParams.from_config(EnvConfig(control_every=10, init_motion="rest"), scene.fps)
    fs = make_feature_set("risk_ext", FeaturesConfig(), env)
    cols = np.arange(N)
    tr = collect_states(scene, cols, env, fs)
    expert = ExpertData(scene=scene.name, feature_set=fs.name, dim=fs.dim, ped_ids=scene.ped_ids, cols=cols,
                        trajectories=tr, svf=tr.svf())
    return scene, env, fs, expert


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_medirl_learns_to_walk_to_the_goal_from_straight_demonstrations(seed):
    scene, env, fs, expert = _setup()
    assert (expert.trajectories.reason == Reason.GOAL).all()
    irl = IrlConfig(iterations=10, rl_updates_per_iter=40, reward_hidden=32, reward_optimizer="adam",
                    reward_lr=0.01, reward_steps=5)
    m = Medirl(scene, expert, env, fs, irl, RlConfig(hidden=32), learn_reward=True,
               rng=np.random.default_rng(seed), generator=torch.Generator().manual_seed(seed))
    rows = [m.run_iteration() for _ in range(irl.iterations + 1)]
    assert rows[0]["goal_rate"] < 0.5                      # the untrained policy does not walk there
    best = min(rows, key=lambda r: (r["svf_diff"], r["iteration"]))   # the `select` stage's rule
    assert best["iteration"] > 0
    assert best["goal_rate"] >= 0.9
    assert best["svf_diff"] < rows[0]["svf_diff"]
