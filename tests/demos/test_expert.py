"""ExpertData: validated at construction, and the round trip through the features file."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from socialnav.demos.expert import ExpertData, load_expert, save_expert
from socialnav.demos.svf import SVF


def test_expert_round_trip_and_first(tiny, tmp_path):
    ex = tiny.expert
    save_expert(tmp_path / "x.npz", ex.scene, ex.feature_set, ex.dim, ex.ped_ids, ex.cols, ex.trajectories)
    back = load_expert(tmp_path / "x.npz")
    np.testing.assert_array_equal(back.trajectories.states, ex.trajectories.states)
    np.testing.assert_array_equal(back.svf.mass, ex.svf.mass)
    three = back.first(3)
    assert three.ped_ids.shape == (3,) and three.trajectories.horizon.shape == (3,)


@pytest.mark.parametrize(("change", "message"), [
    ({"ped_ids": np.arange(3)}, r"ped_ids: expected integer shape \(8,\) \(one per episode\), got \(3,\)"),
    ({"cols": np.arange(8.0)}, r"cols: expected integer shape \(8,\).*float64"),
    ({"dim": 0}, "dim: expected >= 1 features, got 0"),
    ({"dim": 65}, r"trajectories: expected states \[N, 67\] \(dim 65 \+ 2 terminal bits\), got \(\d+, 68\)"),
    ({"svf": SVF(states=np.zeros((2, 5), np.uint8), mass=np.array([0.5, 0.5]))},
     r"svf: expected states \[S, 68\] \(dim 66 \+ 2 terminal bits\), got \(2, 5\)"),
])
def test_expert_data_is_validated(tiny, change, message):
    assert tiny.expert.ped_ids.shape == (8,) and tiny.expert.dim == 66
    with pytest.raises(ValueError, match=f"ExpertData.{message}"):
        replace(tiny.expert, **change)
    assert isinstance(replace(tiny.expert), ExpertData)


def test_expert_demonstrations_are_every_pedestrians_replay_and_what_the_file_holds(params, tmp_path):
    from socialnav.data.synthetic import scene_from_tracks, straight_track
    from socialnav.demos.expert import expert_demonstrations
    from socialnav.env.replay import EnvParams
    from socialnav.features.core import make_feature_set
    from tests.support import expert_of

    scene = scene_from_tracks([straight_track([0.0, 0.0], [1.0, 0.0], 60), straight_track([6.0, 0.5], [-1.0, 0.0], 60),
                               straight_track([3.0, -3.0], [0.0, 1.0], 40)], [0, 5, 10])
    env = EnvParams.from_config(params.env, scene.fps)
    want = expert_of(scene, env, make_feature_set("risk", params.features, env), np.arange(3))
    ex = expert_demonstrations(scene, "risk", params.env, params.features)
    assert (ex.scene, ex.feature_set, ex.dim) == (want.scene, "risk", want.dim)
    for name in ("cols", "ped_ids"):
        np.testing.assert_array_equal(getattr(ex, name), getattr(want, name))
    for name in ("states", "weights", "horizon", "reason"):
        np.testing.assert_array_equal(getattr(ex.trajectories, name), getattr(want.trajectories, name))
    np.testing.assert_array_equal(ex.svf.mass, want.svf.mass)
    svf = save_expert(tmp_path / "x.npz", ex.scene, ex.feature_set, ex.dim, ex.ped_ids, ex.cols, ex.trajectories,
                      svf=ex.svf)
    assert svf is ex.svf
    np.testing.assert_array_equal(load_expert(tmp_path / "x.npz").svf.states, want.svf.states)
