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


def test_per_pedestrian_views_by_hand():
    # Three pedestrians on 5 frames: A (column 0) at frames 1-3 stepping 3-4-5 then 0.6-0.8 m; B (column 1) only at
    # frame 4; C (column 2) at frames 0-4 moving 0.5 m a frame. On screen: frame 0 C; 1-3 A, C; 4 B, C.
    T, P = 5, 3
    pos = np.zeros((T, P, 2), np.float32)
    present = np.zeros((T, P), bool)
    pos[1:4, 0] = [[0, 0], [3, 4], [3.6, 4.8]]
    pos[4, 1] = [9, 9]
    pos[:, 2] = np.column_stack([np.arange(T) * 0.5, np.full(T, -1.0)])
    present[1:4, 0] = present[4, 1] = present[:, 2] = True
    s = Scene(name="hand", fps=25.0, frame0=0, ped_ids=np.array([7, 8, 9]), positions=pos,
              velocities=pos * 2, present=present)
    assert s.first.tolist() == [1, 4, 0] and s.last.tolist() == [3, 4, 4]
    assert s.frame_slots.tolist() == [[2, -1], [0, 2], [0, 2], [0, 2], [1, 2]]
    # The largest step: A's 5 m (not the 0 m -> (9, 9) jump to B's span, nor C's start); B, one frame, 0.
    np.testing.assert_allclose(s.step_max, [5.0, 0.0, 0.5], rtol=1e-6)
    np.testing.assert_array_equal(s.frame_step_max[:, 0], np.float32([0.5, 5, 5, 5, 0, np.nan]))
    # Spans pedestrian by pedestrian: A's 3 frames, B's 1, C's 5.
    assert s.span_cells[1].tolist() == [0, 0, 0, 1, 2, 2, 2, 2, 2]
    assert s.span_cells[0].tolist() == [1, 2, 3, 4, 0, 1, 2, 3, 4]
    np.testing.assert_array_equal(s.span_positions[:3], pos[1:4, 0])
    np.testing.assert_array_equal(s.span_velocities[3], [18, 18])
    np.testing.assert_array_equal(s.frame_pos[4], [[9, 9], [2, -1]])
    np.testing.assert_array_equal(s.frame_vel[2], [[6, 8], [2, -2]])
    assert s.bounds == (0.0, -1.0, 9.0, 9.0)
    assert s.by_first.tolist() == [2, 0, 1] and s.by_last.tolist() == [0, 1, 2]


def test_concat_puts_scenes_back_to_back_by_hand():
    # a: 10 frames, pedestrians 0 (frames 0-9) and 1 (3-7); b: one pedestrian, frames 0-2; 2 empty frames between.
    a = _scene()
    b = scene_from_tracks([straight_track((5, 5), (6, 5), 3)], starts=[0], name="b", ped_ids=[4])
    pooled, col_off, id_off = Scene.concat([a, b], "a+b", [2])
    assert pooled.n_frames == 10 + 2 + 3 and pooled.n_peds == 3
    # Ids renumbered from 0 in scene order (a's 1, 2 -> 0, 1; b's 4 -> 2), the shift of each scene returned.
    assert a.ped_ids.tolist() == [1, 2] and col_off.tolist() == [0, 2] and pooled.ped_ids.tolist() == [0, 1, 2]
    assert id_off.tolist() == [-1, -2]
    assert pooled.first.tolist() == [0, 3, 12] and pooled.last.tolist() == [9, 7, 14]
    # Each scene's cells where they were, moved by its frame and column offsets; nothing anywhere else.
    np.testing.assert_array_equal(pooled.positions[:10, :2], a.positions)
    np.testing.assert_array_equal(pooled.velocities[12:, 2], b.velocities[:, 0])
    assert pooled.present.sum() == a.present.sum() + b.present.sum()
    assert not pooled.present[10:12].any() and not pooled.positions[10:12].any() and not pooled.positions[:10, 2].any()
    assert pooled.frame_slots[13].tolist() == [2, -1] and (pooled.frame_slots[10:12] == -1).all()
    # The grids are ordinary arrays: writable, and a copy equals the pooled one.
    pooled.positions[0, 2] = 1.0
    assert pooled.positions[0, 2, 0] == 1.0 and np.array_equal(pooled.present.copy(), pooled.present)
    with pytest.raises(SceneError, match="1 non-negative gaps"):
        Scene.concat([a, b], "x", [])


def test_a_gap_in_a_pedestrian_s_frames_is_refused():
    present = np.ones((4, 1), bool)
    present[2, 0] = False
    with pytest.raises(SceneError, match="not contiguous"):
        Scene(name="gap", fps=25.0, frame0=0, ped_ids=np.array([1]), positions=np.zeros((4, 1, 2), np.float32),
              velocities=np.zeros((4, 1, 2), np.float32), present=present)
    with pytest.raises(SceneError, match=r"pedestrian\(s\) \[2\] have no frames"):
        Scene(name="empty", fps=25.0, frame0=0, ped_ids=np.array([1, 2]), positions=np.zeros((4, 2, 2), np.float32),
              velocities=np.zeros((4, 2, 2), np.float32),
              present=np.column_stack([np.ones(4, bool), np.zeros(4, bool)]))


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
