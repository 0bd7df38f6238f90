"""Degenerate and messy real data (issue 23, item 5), through `socialnav parse` and `socialnav scenes`.

- a pedestrian with fewer rows than ``data.min_track_rows`` (a single row, in public tracking files)
  is dropped and counted, not a failure of the whole file;
- a gap longer than ``data.max_gap_s`` between two samples of one pedestrian (someone who reappears,
  an id a tracker reuses) splits the track into two pedestrians, counted, in text files and in .vsp;
- a step faster than ``data.max_speed`` (a 9 km jump) is reported: a warning and counts in the json;
- ``frame_step`` metadata is the spacing measured in the file, not the one stated;
- the defaults leave the six UCY scenes (and students003.txt) exactly as they parsed before.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from pipeline.cli import app
from socialnav.config import Params, SceneSource
from socialnav.data.sources import parse_registered

runner = CliRunner()


def _setup(tmp_path: Path, files: dict[str, tuple[str, str | bytes]], data: dict | None = None,
           sources: dict | None = None) -> Path:
    """``raw/<scene>.<ext>`` for every ``{scene: (format, text)}`` and a params file registering them."""
    raw = tmp_path / "raw"
    raw.mkdir()
    scenes = {}
    for name, (fmt, text) in files.items():
        path = raw / f"{name}{'.vsp' if fmt == 'vsp' else '.txt'}"
        path.write_bytes(text if isinstance(text, bytes) else text.encode())
        scenes[name] = {"format": fmt, "file": str(path), **(sources or {}).get(name, {})}
    first = next(iter(files))
    raw_params = {"data": {"scenes": scenes, **(data or {})}, "features": {"scenes": [first]},
                  "train": {"scenes": [first]}, "eval": {"datasets": {"d": [first]}}}
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(raw_params))
    return tmp_path / "params.yaml"


def _parse(tmp_path: Path, params: Path):
    result = runner.invoke(app, ["parse", "--raw", str(tmp_path / "raw"), "--out", str(tmp_path / "scenes"),
                                 "--params", str(params)], env={"NO_COLOR": "1"})
    assert result.exit_code == 0, result.output
    return result


def _meta(tmp_path: Path, name: str) -> dict:
    return json.loads((tmp_path / "scenes" / f"{name}.json").read_text())


def _table(tmp_path: Path, name: str) -> pd.DataFrame:
    return pd.read_parquet(tmp_path / "scenes" / f"{name}.parquet")


def _rows(*peds: tuple[int, list[int], list[tuple[float, float]]]) -> str:
    lines = []
    for pid, frames, xy in peds:
        lines += [f"{f}\t{pid}\t{x}\t{y}" for f, (x, y) in zip(frames, xy)]
    return "\n".join(lines) + "\n"


def _walk(frames: list[int], x0: float = 0.0, y: float = 1.0) -> list[tuple[float, float]]:
    return [(x0 + 0.04 * (f - frames[0]), y) for f in frames]      # 1 m/s at 25 fps


F = list(range(0, 110, 10))


def test_a_single_row_pedestrian_is_dropped_and_counted(tmp_path):
    text = _rows((1, F, _walk(F)), (2, F, _walk(F, y=3.0)), (3, [50], [(2.0, 5.0)]))
    params = _setup(tmp_path, {"s": ("social_gan", text)})
    _parse(tmp_path, params)
    meta = _meta(tmp_path, "s")
    assert meta["n_pedestrians"] == 2 and meta["n_dropped"] == 1
    (d,) = meta["dropped"]
    assert d["ped_id"] == 3 and d["line"] == 23 and "min_track_rows 2" in d["reason"]
    assert sorted(_table(tmp_path, "s")["ped_id"].unique()) == [1, 2]
    listing = runner.invoke(app, ["scenes", "--scenes", str(tmp_path / "scenes"), "--params", str(params)])
    assert listing.exit_code == 0 and "dropped" in listing.output.splitlines()[0], listing.output
    from pipeline.scenes import table

    listed = table(Params.model_validate(yaml.safe_load(params.read_text())), tmp_path / "scenes")
    assert listed["dropped"].tolist() == [1]


def test_min_track_rows_drops_short_tracks(tmp_path):
    text = _rows((1, F, _walk(F)), (2, F[:3], _walk(F[:3], y=3.0)))
    _parse(tmp_path, _setup(tmp_path, {"s": ("social_gan", text)}, data={"min_track_rows": 4}))
    meta = _meta(tmp_path, "s")
    assert meta["n_pedestrians"] == 1 and meta["min_track_rows"] == 4
    assert [(d["ped_id"], d["rows"]) for d in meta["dropped"]] == [(2, 3)]


def test_a_pedestrian_who_reappears_much_later_is_two_pedestrians(tmp_path):
    late = [f + 4700 for f in F]
    text = _rows((1, F + late, _walk(F) + _walk(late, x0=8.0)), (2, F, _walk(F, y=3.0)))
    _parse(tmp_path, _setup(tmp_path, {"s": ("social_gan", text)}))
    meta = _meta(tmp_path, "s")
    assert meta["n_pedestrians"] == 3 and meta["n_split"] == 1
    (cut,) = meta["split"]
    assert cut["ped_id"] == 1 and cut["new_ped_id"] == 3 and cut["gap_frames"] == 4600 and cut["line"] == 12
    table = _table(tmp_path, "s")
    first, again = table[table["ped_id"] == 1], table[table["ped_id"] == 3]
    assert first["frame"].max() == 100 and again["frame"].min() == 4700        # nothing interpolated in between
    assert np.abs(table[["vx", "vy"]].to_numpy()).max() < 1.5                   # nobody walked 8 m in the gap


def _vsp(splines: list[list[tuple[float, float, int]]]) -> bytes:
    lines = [f"{len(splines)} - the number of splines"]
    for pts in splines:
        lines.append(f"{len(pts)} - Num of control points")
        lines += [f"{x} {y} {f} 0 - (2D point, m_id)" for x, y, f in pts]
    return ("\r\n".join(lines) + "\r\n").encode()


def test_a_spline_with_a_long_gap_is_split_too(tmp_path):
    one = [(-100.0 + 10 * k, 0.0, 30 * k) for k in range(4)] + [(50.0 + 10 * k, 0.0, 5000 + 30 * k) for k in range(4)]
    two = [(-100.0 + 10 * k, 50.0, 30 * k) for k in range(5)]
    _parse(tmp_path, _setup(tmp_path, {"v": ("vsp", _vsp([one, two]))}))
    meta = _meta(tmp_path, "v")
    assert meta["n_pedestrians"] == 3 and meta["n_split"] == 1 and meta["split"][0]["new_ped_id"] == 3
    assert meta["split"][0]["line"] == 7                       # the first control point after the gap


def test_a_jump_of_kilometres_is_reported(tmp_path):
    xy = _walk(F)
    xy[6] = (9000.0, 1.0)                                    # 9 km away for one row
    text = _rows((1, F, xy), (2, F, _walk(F, y=3.0)))
    result = _parse(tmp_path, _setup(tmp_path, {"s": ("social_gan", text)}))
    meta = _meta(tmp_path, "s")
    assert meta["n_fast"] == 1 and meta["fast"][0]["ped_id"] == 1 and meta["fastest_mps"] > 20_000
    warning = [ln for ln in result.stderr.splitlines() if ln.startswith("warning:")]
    assert len(warning) == 1 and "s.txt:7:" in warning[0] and "data.max_speed 5 m/s" in warning[0], result.stderr


def test_frame_step_metadata_is_the_spacing_measured(tmp_path):
    text = _rows((1, F, _walk(F)), (2, F, _walk(F, y=3.0)))
    _parse(tmp_path, _setup(tmp_path, {"s": ("social_gan", text)}, sources={"s": {"frame_step": 5}}))
    meta = _meta(tmp_path, "s")
    assert meta["frame_step"] == 10 and meta["frame_step_stated"] == 5 and meta["annotation_hz"] == 2.5


# The table (frame, ped_id, x, y, vx, vy) each default-parsed scene had before issue 23: sha256 of its columns'
# bytes, first 32 hex digits (not of the parquet file, whose bytes also depend on the pyarrow version).
BEFORE = {
    "students001": "841237251d6f37e4644a0e4268df1f24",
    "students003": "439738625b5215e549ba2af59a720f6b",
    "crowds_zara01": "f22e505ebab42bf3cbefc2395ac3c745",
    "crowds_zara02": "0b94494f14709e6d379632f4ada13a99",    # its longest gap: 110.8 s, under data.max_gap_s
    "crowds_zara03": "bed5bdb6bd5cdfb1447ba6a7406183ae",
    "uni_examples": "93a068e3cd3a561dd3b83e68738825ec",
    "students003_txt": "b8d56ca89981cd030b6d7c20cd35aa87",
}


@pytest.mark.parametrize("name", list(BEFORE))
def test_the_defaults_leave_the_ucy_scenes_as_they_were(mirror, name):
    params = Params()
    src = (SceneSource(format="social_gan", file="students003.txt", video_fps=25.0) if name.endswith("_txt")
           else params.data.scenes[name])
    parsed = parse_registered(name, src, mirror / src.file, params.data)
    table = parsed.scene.to_table()
    h = hashlib.sha256()
    for c in ("frame", "ped_id", "x", "y", "vx", "vy"):
        h.update(np.ascontiguousarray(table[c].to_numpy()).tobytes())
    assert h.hexdigest()[:32] == BEFORE[name]
    assert parsed.provenance["n_split"] == 0 and parsed.provenance["n_fast"] == 0 and not parsed.warnings
