"""Scene: validated dense arrays, the per-frame compact view, and round trips through parquet."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pandas as pd
import pytest

from socialnav.data.scene import Scene, SceneError, finite_difference_velocity
from socialnav.data.synthetic import scene_from_tracks, straight_track


def _scene():
    return scene_from_tracks([straight_track((0, 0), (1, 0), 10), straight_track((1, 1), (0, 1), 5)], starts=[0, 3])


def test_arrays_and_compact_view():
    s = _scene()
    assert s.n_frames == 10 and s.n_peds == 2 and s.peak_concurrency == 2
    assert s.first.tolist() == [0, 3] and s.last.tolist() == [9, 7] and s.lengths.tolist() == [10, 5]
    assert s.frame_slots[0].tolist() == [0, -1] and s.frame_slots[4].tolist() == [0, 1]
    # The padded compact copy has one empty frame after the scene.
    assert s.frame_slots_padded.shape == (11, 2) and (s.frame_slots_padded[10] == -1).all()
    np.testing.assert_array_equal(s.frame_pos[4, 1], s.positions[4, 1])


def test_velocity_forward_difference_at_first_frame():
    pos = np.zeros((3, 1, 2), np.float32)
    pos[:, 0, 0] = [0.0, 0.04, 0.12]
    vel = finite_difference_velocity(pos, np.ones((3, 1), bool), 25.0)
    np.testing.assert_allclose(vel[:, 0, 0], [1.0, 1.0, 2.0], rtol=1e-5)


def _digest(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_parquet_round_trip(tmp_path):
    s = _scene()
    s.to_table().to_parquet(tmp_path / "x.parquet")
    (tmp_path / "x.json").write_text(json.dumps({"fps": 25.0, "parquet_sha256": _digest(tmp_path / "x.parquet")}))
    back = Scene.load(tmp_path / "x.parquet", fps=25.0)
    np.testing.assert_array_equal(back.positions, s.positions)
    np.testing.assert_array_equal(back.present, s.present)


def test_load_takes_the_fps_from_the_metadata(tmp_path):
    s = _scene()
    s.to_table().to_parquet(tmp_path / "x.parquet")
    with pytest.raises(SceneError, match=r"x\.json: scene metadata not found"):
        Scene.load(tmp_path / "x.parquet")
    (tmp_path / "x.json").write_text(json.dumps({"name": "x"}))
    with pytest.raises(SceneError, match=r"x\.json: expected a key 'fps'"):
        Scene.load(tmp_path / "x.parquet")
    (tmp_path / "x.json").write_text(json.dumps({"fps": 12.5}))
    with pytest.raises(SceneError, match=r"x\.json: key 'parquet_sha256': expected the sha256 of x\.parquet"):
        Scene.load(tmp_path / "x.parquet")
    (tmp_path / "x.json").write_text(json.dumps({"fps": 12.5, "parquet_sha256": _digest(tmp_path / "x.parquet")}))
    assert Scene.load(tmp_path / "x.parquet").fps == 12.5
    with pytest.raises(SceneError, match=r"x\.json: key 'fps': 12\.5, but data\.fps is 25\.0"):
        Scene.load(tmp_path / "x.parquet", fps=25.0)


def test_goals_and_mean_speeds():
    # Ped 1: 9 frames of 1 m/s along x; ped 2: 1 m/s along y, then stands for 4 frames.
    hold = np.concatenate([straight_track((1, 1), (0, 1), 5), np.tile([[1.0, 1.16]], (4, 1))])
    s = scene_from_tracks([straight_track((0, 0), (1, 0), 10), hold], starts=[0, 1])
    np.testing.assert_allclose(s.goals(np.array([1, 0])), [[1.0, 1.16], [0.36, 0.0]], atol=1e-6)
    assert s.goals(np.array([0])).dtype == np.float64
    # Path length / duration: ped 2 walks 0.16 m in 8 frames (0.32 s) -> 0.5 m/s.
    np.testing.assert_allclose(s.mean_speeds(np.array([0, 1])), [1.0, 0.5], atol=1e-5)
    one = scene_from_tracks([np.zeros((1, 2)), straight_track((0, 0), (1, 0), 3)])
    assert one.mean_speeds(np.array([0]))[0] == 0.0                  # a one-frame track has no speed


def test_scene_without_needed_arrays_fails_clearly(tmp_path):
    table = _scene().to_table().drop(columns=["vx"])
    with pytest.raises(SceneError, match=r"lacks column\(s\) \['vx'\]"):
        Scene.from_table("bad", table, 25.0)
    with pytest.raises(SceneError, match="empty table"):
        Scene.from_table("bad", pd.DataFrame(columns=["frame", "ped_id", "x", "y", "vx", "vy"]), 25.0)
    with pytest.raises(SceneError, match="not found"):
        Scene.load(tmp_path / "missing.parquet")
    gap = _scene().to_table()
    gap = gap[~((gap.ped_id == 1) & (gap.frame == 5))]
    with pytest.raises(SceneError, match="not contiguous"):
        Scene.from_table("gap", gap, 25.0)
    dup = pd.concat([_scene().to_table().iloc[:1], _scene().to_table()])
    with pytest.raises(SceneError, match="duplicate"):
        Scene.from_table("dup", dup, 25.0)
