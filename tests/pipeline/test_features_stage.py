"""The `features` stage on small scenes: expert trajectories, SVF, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline import features as stage
from socialnav.artifacts import ScenesFolder
from socialnav.config import Params
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.demos.expert import load_expert
from socialnav.errors import InputError


def _write_scene(folder, name, scene):
    assert scene.name == name
    ScenesFolder(folder).save(scene)


def test_stage_writes_expert_npz(tmp_path):
    tracks = [straight_track((0, 0), (1, 0), 30), straight_track((0, 3), (0.5, 0.2), 50),
              straight_track((5, 5), (-1, 0), 20)]
    scene = scene_from_tracks(tracks, starts=[0, 5, 10], name="students003")
    _write_scene(tmp_path / "scenes", "students003", scene)
    params = Params.model_validate({"features": {"scenes": ["students003"]}})
    stage.run(params, feature_set="risk", scenes=tmp_path / "scenes", out=tmp_path / "f")
    ex = load_expert(tmp_path / "f" / "students003.npz")
    assert ex.feature_set == "risk" and ex.dim == 66 and ex.ped_ids.tolist() == [1, 2, 3]
    tr = ex.trajectories
    # Every pedestrian is counted for exactly H_p = ceil(1.5 T_p) steps, padding included.
    frames = np.ceil(1.5 * np.array([29, 49, 19])).astype(int)                 # H_p = [44, 74, 29] frames
    np.testing.assert_array_equal(tr.horizon, np.ceil(frames / 10).astype(int))   # decisions at k = 10
    np.testing.assert_allclose(np.bincount(tr.episode, weights=tr.weights), tr.horizon)
    assert ex.svf.mass.sum() == pytest.approx(1.0)
    # Demonstrations end at the goal: the last counted state of each is a goal state, which keeps the
    # features where it ended (features.terminal_features: last) - at the goal, facing on: goal sector 0.
    last = tr.states[tr.offsets[1:] - 1]
    assert (last[:, -2] == 1).all() and (last[:, -1] == 0).all() and (last[:, :8].sum(axis=1) == 1).all()
    # The first n pedestrians, renormalised on their own.
    sub = ex.first(2)
    assert sub.svf.mass.sum() == pytest.approx(1.0) and sub.trajectories.horizon.size == 2


def test_stage_missing_scene_fails_without_output(tmp_path):
    params = Params.model_validate({"features": {"scenes": ["students003"]}})
    with pytest.raises(InputError, match="students003.parquet"):
        stage.run(params, feature_set="risk", scenes=tmp_path / "nothing", out=tmp_path / "f")
    assert not (tmp_path / "f").exists()
