"""Social-GAN ``frame ped x y`` and ETH ``obsmat.txt`` parsers: time step from frame spacing and video fps."""

from __future__ import annotations

import numpy as np
import pytest

from socialnav.data.text_formats import load_obsmat, load_social_gan, obsmat_rows, social_gan_rows
from socialnav.errors import InputError


def _check_rows_reproduced(scene, rows: np.ndarray) -> None:
    """At every annotated (frame, pedestrian), the 25 fps scene holds the annotated position."""
    col = {int(p): j for j, p in enumerate(scene.ped_ids)}
    keep = np.isin(rows[:, 1], scene.ped_ids)
    c = np.array([col[int(p)] for p in rows[keep, 1]])
    t = rows[keep, 0].astype(int) - scene.frame0
    assert scene.present[t, c].all()
    np.testing.assert_allclose(scene.positions[t, c], rows[keep, 2:4], atol=1e-5)


def test_social_gan_students003(mirror):
    parsed = load_social_gan(mirror / "students003.txt", "students003", video_fps=25.0)
    s = parsed.scene
    assert (parsed.frame_step, parsed.video_fps, parsed.annotation_dt) == (10, 25.0, 0.4)
    assert s.fps == 25.0 and s.n_peds == 434 and parsed.dropped == []
    assert (s.frame0, s.frame0 + s.n_frames - 1) == (0, 5400)
    rows = social_gan_rows(mirror / "students003.txt")
    assert rows.shape == (17953, 4)
    _check_rows_reproduced(s, rows)
    # linear in between two rows of pedestrian 1 (frames 0 and 10)
    j = s.column(1)
    r = rows[rows[:, 1] == 1]
    np.testing.assert_allclose(s.positions[5, j], (r[0, 2:4] + r[1, 2:4]) / 2, atol=1e-5)
    np.testing.assert_allclose(s.velocities[5, j], (r[1, 2:4] - r[0, 2:4]) / 0.4, rtol=1e-3)


def test_social_gan_agrees_with_vsp(mirror, real_vsp):
    """Both routes give the same pedestrians at the txt rows inside the spline spans (docs/data.md §2b)."""
    txt = load_social_gan(mirror / "students003.txt", "students003", video_fps=25.0).scene
    vsp = real_vsp("students003").scene
    frames = np.arange(0, 5401, 10)
    for pid in vsp.ped_ids[:50]:
        a, b = vsp.column(pid), txt.column(pid)
        f = frames[(frames >= vsp.first[a] + vsp.frame0) & (frames <= vsp.last[a] + vsp.frame0)]
        np.testing.assert_allclose(vsp.positions[f - vsp.frame0, a], txt.positions[f - txt.frame0, b], atol=0.01)


def test_obsmat_students03(mirror):
    path = mirror / "opentraj_obsmat" / "students03" / "obsmat.txt"
    parsed = load_obsmat(path, "students03", video_fps=25.0)
    s = parsed.scene
    assert (parsed.frame_step, parsed.annotation_dt) == (10, 0.4)
    assert s.n_peds == 428 and int(s.ped_ids.max()) == 473
    assert (s.frame0, s.frame0 + s.n_frames - 1) == (1, 5391)
    rows = obsmat_rows(path)  # x = column 2, y = column 4
    raw = np.loadtxt(path)
    np.testing.assert_array_equal(rows[:, 2:4], raw[:, [2, 4]])
    _check_rows_reproduced(s, rows)
    speeds = np.linalg.norm(s.velocities[s.present], axis=1)
    assert 0.3 < np.median(speeds) < 2.0


def _obsmat_line(frame: int, ped: int, x: float, y: float) -> str:
    return f"{frame:e} {ped:e} {x:e} 0.0 {y:e} 0.0 0.0 0.0"


def test_time_step_from_frame_spacing_and_video_fps(tmp_path):
    # an ETH-like file: rows every 6 frames of a 15 fps video = 2.5 fps (dt 0.4 s)
    path = tmp_path / "obsmat.txt"
    path.write_text("\n".join([_obsmat_line(0, 1, 0.0, 0.0), _obsmat_line(6, 1, 0.4, 0.0),
                               _obsmat_line(12, 1, 0.8, 0.4), _obsmat_line(6, 2, 5.0, 5.0),
                               _obsmat_line(12, 2, 5.0, 5.0)]) + "\n")
    parsed = load_obsmat(path, "eth", video_fps=15.0)
    s = parsed.scene
    assert parsed.frame_step == 6 and parsed.annotation_dt == pytest.approx(0.4)
    # 0.8 s at 25 fps: frames 0..20; pedestrian 2 from 0.4 s = frame 10
    assert s.fps == 25.0 and s.n_frames == 21
    np.testing.assert_array_equal(s.first, [0, 10])
    np.testing.assert_allclose(s.positions[5, 0], [0.2, 0.0], atol=1e-6)  # 0.2 s
    np.testing.assert_allclose(s.positions[15, 0], [0.6, 0.2], atol=1e-6)  # 0.6 s
    np.testing.assert_allclose(s.velocities[3, 0], [1.0, 0.0], atol=1e-5)  # 0.4 m in 0.4 s
    np.testing.assert_allclose(s.velocities[12:, 1], 0.0, atol=1e-6)
    # the same rows read as 25 fps video would be 0.24 s apart: a different scene
    assert load_obsmat(path, "eth", video_fps=25.0).scene.n_frames == 13


def test_single_row_pedestrian_is_dropped_naming_its_line(tmp_path):
    path = tmp_path / "s.txt"
    path.write_text("0\t1\t1.0\t2.0\n10\t1\t2.0\t2.0\n10\t2\t5.0\t5.0\n")
    parsed = load_social_gan(path, "s", video_fps=25.0)          # data.min_track_rows: 2 (issue 23)
    assert parsed.scene.ped_ids.tolist() == [1]
    assert parsed.dropped == [{"ped_id": 2, "line": 3, "rows": 1, "reason": "1 row < min_track_rows 2"}]
    path.write_text("10\t2\t5.0\t5.0\n")
    with pytest.raises(InputError, match=r"s\.txt: no pedestrian has 2 or more rows"):
        load_social_gan(path, "s", video_fps=25.0)


def test_frames_off_the_stated_step_are_an_error_naming_the_line(tmp_path):
    path = tmp_path / "s.txt"
    path.write_text("0 1 1.0 2.0\n10 1 2.0 2.0\n25 1 3.0 2.0\n")
    with pytest.raises(InputError, match=r"s\.txt:3: frame 25 is not on the stated annotation step \(frame_step 10"):
        load_social_gan(path, "s", video_fps=25.0, frame_step=10)
    assert load_social_gan(path, "s", video_fps=25.0).frame_step in (10, 15)     # not stated: inferred


def test_rows_in_any_order(tmp_path):
    path = tmp_path / "s.txt"
    path.write_text("20 1 3.0 0.0\n0 1 1.0 0.0\n10 1 2.0 0.0\n")
    s = load_social_gan(path, "s", video_fps=25.0).scene
    np.testing.assert_allclose(s.positions[:, 0, 0], np.linspace(1.0, 3.0, 21), atol=1e-6)


@pytest.mark.parametrize(("text", "line", "words"), [
    ("0 1 1.0 2.0\n10 1 abc 2.0\n", 2, "expected numbers"),
    ("0 1 1.0 2.0\n10 1 2.0\n", 2, "expected 4 columns"),
    ("0 1 1.0 2.0\n10 1 inf 2.0\n", 2, "finite"),
    ("0 1.5 1.0 2.0\n10 1 2.0 2.0\n", 1, "integer frame and pedestrian id"),
    ("0 1 1.0 2.0\n10 1 2.0 2.0\n0 1 1.5 2.0\n", 3, "appears twice (lines 1 and 3)"),
])
def test_bad_text_names_file_and_line(tmp_path, text, line, words):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        load_social_gan(path, "bad", video_fps=25.0)
    assert f"{path}:{line}:" in str(err.value) and words in str(err.value), str(err.value)


def test_bad_obsmat_columns(tmp_path):
    path = tmp_path / "obsmat.txt"
    path.write_text("1 1 0.5 0.0 1.0\n")
    with pytest.raises(InputError, match=r"obsmat.txt:1: expected 8 columns"):
        load_obsmat(path, "eth", video_fps=25.0)


def test_empty_text(tmp_path):
    path = tmp_path / "empty.txt"
    path.write_text("\n\n")
    with pytest.raises(InputError, match="empty.txt: empty file"):
        load_social_gan(path, "empty", video_fps=25.0)
