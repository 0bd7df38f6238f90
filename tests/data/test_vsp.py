"""The .vsp parser: known answers on synthetic files, bad-input errors, and the paper's counts on the real files."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from socialnav.config import UCY_PINS, UCY_SCENES, DataConfig, PixelToMetre
from socialnav.data.vsp import load_vsp_scene, read_vsp
from socialnav.errors import InputError

VSP_SHA256 = {name: sha for name, (_, sha) in UCY_PINS.items()}

SX, OX, SY, OY = 0.02104651, 360.0, 0.02386598, 288.0  # docs/method.md §1 pixel -> metre map


def metres(x_px: float, y_px: float) -> tuple[float, float]:
    return SX * (x_px + OX), SY * (y_px + OY)


# ----------------------------------------------------------------- synthetic, known answers
def test_splines_and_ids(write_vsp, good_splines):
    splines, digest = read_vsp(write_vsp(good_splines))
    assert [s.ped_id for s in splines] == [1, 2, 3]
    assert [s.line for s in splines] == [2, 7, 13]  # header lines, 1-based
    assert [s.n_points for s in splines] == [4, 5, 3]
    np.testing.assert_array_equal(splines[0].frames, [0, 20, 40, 60])
    np.testing.assert_array_equal(splines[0].x_px, [-100, -50, 0, 50])  # leading '-' is a number, not a comment
    assert len(digest) == 64


def test_scene_known_answer(write_vsp, good_splines):
    parsed = load_vsp_scene(write_vsp(good_splines), "students003", DataConfig())
    s = parsed.scene
    assert s.fps == 25.0 and s.frame0 == 0 and s.n_frames == 81
    np.testing.assert_array_equal(s.ped_ids, [1, 2])  # spline 3 (3 points) dropped
    assert parsed.n_splines == 3
    assert parsed.dropped == [{"ped_id": 3, "line": 13, "control_points": 3,
                               "reason": "3 control points < min_control_points 4"}]
    # every integer frame from the first to the last control frame
    np.testing.assert_array_equal(s.first, [0, 5])
    np.testing.assert_array_equal(s.last, [60, 80])
    # control points land exactly, in metres
    np.testing.assert_allclose(s.positions[0, 0], metres(-100, 0), atol=1e-6)
    np.testing.assert_allclose(s.positions[60, 0], metres(50, -5), atol=1e-6)
    # linear in between: frame 10 is half-way between the first two control points
    np.testing.assert_allclose(s.positions[10, 0], metres(-75, 5), atol=1e-6)
    # velocity: forward difference at the first frame, backward elsewhere, m/s
    v01 = np.array([50 / 20 * SX * 25, 10 / 20 * SY * 25])
    np.testing.assert_allclose(s.velocities[0, 0], v01, rtol=1e-5)
    np.testing.assert_allclose(s.velocities[20, 0], v01, rtol=1e-5)
    np.testing.assert_allclose(s.velocities[21, 0], [50 / 20 * SX * 25, 0.0], rtol=1e-5, atol=1e-6)
    assert not s.present[61:, 0].any() and not s.present[:5, 1].any()


def test_min_control_points(write_vsp, good_splines):
    path = write_vsp(good_splines)
    assert load_vsp_scene(path, "students003", DataConfig(min_control_points=2)).scene.n_peds == 3
    parsed = load_vsp_scene(path, "students003", DataConfig(min_control_points=5))
    np.testing.assert_array_equal(parsed.scene.ped_ids, [2])
    assert [d["ped_id"] for d in parsed.dropped] == [1, 3]
    with pytest.raises(InputError, match="min_control_points=6"):
        load_vsp_scene(path, "students003", DataConfig(min_control_points=6))


def test_stops_after_n_splines(write_vsp, vsp_text, good_splines):
    tail = ("2 - number of line obstacles\r\n"
            "-379.000000 -300.000000 380.000000 -300.000000 1 - left(x,y) right(x,y), type\r\n"
            "-359.000000 120.000000 -207.000000 120.000000 1 - left(x,y) right(x,y), type\r\n"
            "1 - number of cylinder obstacles\r\n136.000000 -270.000000 (center)\r\n")
    splines, _ = read_vsp(write_vsp(vsp_text(good_splines, tail=tail)))
    assert len(splines) == 3


@pytest.mark.parametrize("method", ["linear", "pchip"])
def test_never_overshoots(write_vsp, segment_bounds, method):
    # a long stand-still next to fast segments: where an interpolating cubic spline overshoots
    pts = [(0.0, 0.0, 0, 0.0), (100.0, 0.0, 10, 0.0), (101.0, 1.0, 400, 0.0), (200.0, 80.0, 410, 0.0),
           (200.0, -50.0, 420, 0.0)]
    s = load_vsp_scene(write_vsp([pts]), "students003", DataConfig(interpolation=method)).scene
    frames = np.array([p[2] for p in pts], float)
    ctrl = np.array([metres(p[0], p[1]) for p in pts])
    lo, hi = segment_bounds(frames, ctrl, np.arange(421.0))
    assert np.all(s.positions[:, 0] >= lo - 1e-5) and np.all(s.positions[:, 0] <= hi + 1e-5)
    np.testing.assert_allclose(s.positions[frames.astype(int), 0], ctrl, atol=1e-5)  # interpolating


def test_resample_to_other_fps(write_vsp, good_splines):
    full = load_vsp_scene(write_vsp(good_splines), "students003", DataConfig()).scene
    half = load_vsp_scene(write_vsp(good_splines), "students003", DataConfig(fps=12.5)).scene
    assert half.fps == 12.5
    np.testing.assert_array_equal(half.first, [0, 3])  # video frames 0 and 6 (first frame >= 5)
    np.testing.assert_array_equal(half.last, [30, 40])
    np.testing.assert_allclose(half.positions[:31, 0], full.positions[0:61:2, 0], atol=1e-6)


# ----------------------------------------------------------------- bad input
def _lines(text: str) -> list[str]:
    return text.split("\r\n")


def _replace_line(text: str, lineno: int, new: str) -> str:
    lines = _lines(text)
    lines[lineno - 1] = new
    return "\r\n".join(lines)


BAD = {
    # name: (edit of the good file's text, line named in the message, words in the message)
    "fewer_splines": (lambda t, vt, g: vt(g[:2], n=3), 12, "2 of the 3 announced splines"),
    "fewer_points": (lambda t, vt, g: "\r\n".join(_lines(t)[:14]), 14, "1 of its 3 announced control points"),
    "non_numeric": (lambda t, vt, g: _replace_line(t, 4, "-50.000000 abc 20 -90.0 - (2D point, m_id)"), 4,
                    "expected 4 numbers"),
    "three_fields": (lambda t, vt, g: _replace_line(t, 4, "-50.000000 10.0 20 - (2D point, m_id)"), 4,
                     "4 numbers"),
    "nan": (lambda t, vt, g: _replace_line(t, 4, "nan 10.0 20 -90.0 - (2D point, m_id)"), 4, "finite"),
    "fractional_frame": (lambda t, vt, g: _replace_line(t, 4, "-50.0 10.0 20.5 -90.0 - (2D point, m_id)"), 4,
                         "integer frame"),
    "frames_backwards": (lambda t, vt, g: _replace_line(t, 10, "210.0 -60.0 10 0.0 - (2D point, m_id)"), 10,
                         "strictly increasing"),
    "frames_repeated": (lambda t, vt, g: _replace_line(t, 10, "210.0 -60.0 15 0.0 - (2D point, m_id)"), 10,
                        "strictly increasing"),
    "bad_count": (lambda t, vt, g: _replace_line(t, 1, "three - the number of splines"), 1,
                  "the number of splines"),
    "point_instead_of_header": (lambda t, vt, g: _replace_line(t, 7, "200.0 -100.0 5 0.0 - (2D point, m_id)"), 7,
                                "Num of control points"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_names_file_and_line(case, write_vsp, vsp_text, good_splines):
    edit, line, words = BAD[case]
    path = write_vsp(edit(vsp_text(good_splines), vsp_text, good_splines))
    with pytest.raises(InputError) as err:
        load_vsp_scene(path, "students003", DataConfig())
    msg = str(err.value)
    assert f"{path}:{line}:" in msg and words in msg, msg


@pytest.mark.parametrize("content", ["", "\r\n  \r\n"])
def test_empty_file(write_vsp, content):
    path = write_vsp(content)
    with pytest.raises(InputError, match="empty file; expected line 1") as err:
        read_vsp(path)
    assert "students003.vsp" in str(err.value)


def test_not_utf8(write_vsp):
    path = write_vsp(b"1 - the number of splines\r\n\xff\xfe - Num of control points\r\n")
    with pytest.raises(InputError, match=":2: expected a text file") as err:
        read_vsp(path)
    assert "students003.vsp" in str(err.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="students003.vsp: file not found"):
        load_vsp_scene(tmp_path / "students003.vsp", "students003", DataConfig())


def test_any_name_and_its_own_pixel_map(write_vsp, good_splines):
    # Names are free (the registry names scenes); a registered pixel -> metre map replaces UCY's.
    path = write_vsp(good_splines, name="my_camera.vsp")
    ucy = load_vsp_scene(path, "my_camera", DataConfig()).scene
    twice = PixelToMetre(x_scale=2 * SX, x_offset=OX, y_scale=2 * SY, y_offset=OY)
    doubled = load_vsp_scene(path, "my_camera", DataConfig(), pixel_to_metre=twice).scene
    assert ucy.name == "my_camera"
    np.testing.assert_allclose(doubled.positions[ucy.present], 2 * ucy.positions[ucy.present], rtol=1e-6)


def test_checksum_mismatch(write_vsp, good_splines):
    path = write_vsp(good_splines)
    with pytest.raises(InputError, match="sha256 mismatch") as err:
        load_vsp_scene(path, "students003", DataConfig(), sha256=VSP_SHA256["students003"])
    assert str(path) in str(err.value) and VSP_SHA256["students003"] in str(err.value)


# ----------------------------------------------------------------- the real files
SPLINES = {"students001": (415, 6173, 410), "students003": (434, 5779, 430), "crowds_zara01": (148, 1520, 148),
           "crowds_zara02": (204, 2375, 203), "crowds_zara03": (137, 1505, 136), "uni_examples": (118, 1085, 118)}


@pytest.mark.parametrize("name", UCY_SCENES)
def test_real_counts_and_ids(name, mirror, all_real):
    n_splines, n_points, n_peds = SPLINES[name]
    splines, digest = read_vsp(mirror / f"{name}.vsp")
    assert digest == VSP_SHA256[name]
    assert len(splines) == n_splines and sum(s.n_points for s in splines) == n_points
    parsed = all_real[name]
    assert parsed.scene.n_peds == n_peds and parsed.scene.fps == 25.0
    # ped_id = 1-based spline position; dropped splines (<= 3 control points) leave gaps
    kept = [s.ped_id for s in splines if s.n_points >= 4]
    np.testing.assert_array_equal(parsed.scene.ped_ids, kept)
    assert sorted(kept + [d["ped_id"] for d in parsed.dropped]) == list(range(1, n_splines + 1))
    assert all(d["control_points"] <= 3 for d in parsed.dropped)
    # every integer frame from the first to the last control frame
    by_id = {s.ped_id: s for s in splines}
    np.testing.assert_array_equal(parsed.scene.first + parsed.scene.frame0, [by_id[p].frames[0] for p in kept])
    np.testing.assert_array_equal(parsed.scene.last + parsed.scene.frame0, [by_id[p].frames[-1] for p in kept])


def _paper(scenes) -> np.ndarray:
    """Lengths in the paper's convention (last - first - 1, docs/data.md §3b), pooled."""
    return np.concatenate([s.scene.last - s.scene.first - 1 for s in scenes])


def test_paper_numbers_students003(all_real):
    s = all_real["students003"].scene
    lengths = _paper([all_real["students003"]])
    assert s.n_peds == 430
    assert (lengths.min(), lengths.max()) == (53, 2875)
    assert lengths.mean() == pytest.approx(406.2, abs=0.05)
    assert (s.lengths.min(), s.lengths.max()) == (55, 2877)  # frames present, last - first + 1


def test_paper_numbers_zara_and_students001(all_real):
    zara = _paper([all_real[f"crowds_zara0{i}"] for i in (1, 2, 3)])
    assert zara.size == 487 and (zara.min(), zara.max()) == (52, 5827)
    assert zara.mean() == pytest.approx(396.8, abs=0.05)
    s001 = _paper([all_real["students001"]])
    assert s001.size == 410 and (s001.min(), s001.max()) == (39, 3506)  # paper: ~1.54x longer (docs/data.md §3b)
    assert s001.mean() == pytest.approx(520.5, abs=0.05)


@pytest.mark.parametrize("name", UCY_SCENES)
def test_linear_reproduces_social_gan_txt(name, mirror, all_real):
    """Within each pedestrian's annotated span, linear positions match the 2.5 fps metre file to 1 cm."""
    s = all_real[name].scene
    txt = pd.read_csv(mirror / f"{name}.txt", sep=r"\s+", header=None, names=["frame", "ped", "x", "y"])
    col = pd.Series(np.arange(s.n_peds), index=s.ped_ids)
    txt = txt[txt["ped"].isin(s.ped_ids)]  # txt keeps the dropped splines, under the same ids
    c = col[txt["ped"].astype(int)].to_numpy()
    t = txt["frame"].to_numpy(int) - s.frame0
    inside = (t >= s.first[c]) & (t <= s.last[c])
    assert inside.sum() > 0.9 * len(txt)
    err = np.abs(s.positions[t[inside], c[inside]] - txt[["x", "y"]].to_numpy()[inside])
    assert err.max() < 0.01, f"{name}: max deviation {err.max():.4f} m"


@pytest.mark.parametrize("name", ["students001", "students003"])
def test_real_pchip_stays_between_control_points(name, mirror, real_vsp, segment_bounds):
    s = real_vsp(name, interpolation="pchip").scene
    splines = {sp.ped_id: sp for sp in read_vsp(mirror / f"{name}.vsp")[0]}
    p2m = PixelToMetre()
    for j, pid in enumerate(s.ped_ids):
        sp = splines[int(pid)]
        at = np.arange(s.first[j], s.last[j] + 1)
        lo, hi = segment_bounds(sp.frames.astype(float), sp.metres(p2m), (at + s.frame0).astype(float))
        pos = s.positions[at, j]
        assert np.all(pos >= lo - 1e-4) and np.all(pos <= hi + 1e-4), f"{name} pedestrian {pid} overshoots"


def test_real_velocity_is_finite_difference(all_real):
    s = all_real["students003"].scene
    both = s.present[1:] & s.present[:-1]
    back = (s.positions[1:].astype(np.float64) - s.positions[:-1]) * 25
    np.testing.assert_allclose(s.velocities[1:][both], back[both], atol=1e-3)
    speeds = np.linalg.norm(s.velocities[s.present], axis=1)
    assert 0.3 < np.median(speeds) < 2.0  # walking speeds, m/s
