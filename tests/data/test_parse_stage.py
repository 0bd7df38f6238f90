"""The parse stage: raw .vsp → <scene>.parquet + <scene>.json; all scenes validated before any write."""

from __future__ import annotations

import hashlib
import json
import os
import shutil

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from pipeline import fetch as fetch_stage
from pipeline import parse as stage
from pipeline.cli import app
from socialnav.config import UCY_PINS, DataConfig, Params, default_registry, ucy_registry
from socialnav.data.scene import COLUMNS, Scene
from socialnav.errors import InputError

VSP_SHA256 = {name: sha for name, (_, sha) in UCY_PINS.items()}


def _params(scenes: list[str] | None = None, **data) -> Params:
    """Params with the UCY registry (or the subset ``scenes``) and no download."""
    if scenes is None:
        return Params(data=DataConfig(download=False, **data))
    registry = {n: s.model_dump() for n, s in ucy_registry().items() if n in scenes}
    return Params.model_validate({"data": {"download": False, "scenes": registry, **data},
                                  "features": {"scenes": scenes[:1]}, "train": {"scenes": scenes[:1]},
                                  "eval": {"datasets": {"d": scenes}}})


@pytest.fixture
def raw(tmp_path, mirror):
    """A fetched raw folder with all six real files."""
    folder = tmp_path / "raw"
    fetch_stage.run(_params(), out=folder, mirror=mirror)
    return folder


def _listing(folder) -> list[str]:
    return sorted(os.listdir(folder)) if folder.exists() else []


def test_fetch_then_parse(tmp_path, raw, capsys):
    out = tmp_path / "scenes"
    params = _params(scenes=["students003", "uni_examples"])
    stage.run(params, raw=raw, out=out, only=None)
    assert _listing(out) == ["students003.json", "students003.parquet", "uni_examples.json", "uni_examples.parquet"]
    summary = capsys.readouterr().out
    assert "students003" in summary and "430 peds" in summary and "53–2875 mean 406.2" in summary

    table = pd.read_parquet(out / "students003.parquet")
    assert tuple(table.columns) == COLUMNS
    assert table["frame"].dtype == np.int64 and table["ped_id"].dtype == np.int64
    scene = Scene.load(out / "students003.parquet")
    assert scene.fps == 25.0 and scene.n_peds == 430 and len(table) == scene.present.sum() == 175508

    meta = json.loads((out / "students003.json").read_text())
    assert meta["n_pedestrians"] == 430 and meta["fps"] == 25.0
    assert meta["length_paper"]["min"] == 53 and meta["length_paper"]["max"] == 2875
    assert meta["length_paper"]["mean"] == pytest.approx(406.2, abs=0.05)
    assert meta["length_frames"]["min"] == 55 and meta["length_frames"]["max"] == 2877
    assert meta["source_file"] == "students003.vsp" and meta["sha256"] == VSP_SHA256["students003"]
    assert meta["interpolation"] == "linear" and meta["min_control_points"] == 4
    assert meta["n_splines"] == 434 and meta["n_dropped"] == 4
    assert [d["ped_id"] for d in meta["dropped"]] == [289, 290, 299, 408]
    assert all("control points < min_control_points 4" in d["reason"] for d in meta["dropped"])
    assert meta["pixel_to_metre"] == {"x_scale": 0.02104651, "x_offset": 360.0, "y_scale": 0.02386598,
                                      "y_offset": 288.0}


def test_only_and_pchip(tmp_path, raw):
    out = tmp_path / "scenes"
    stage.run(_params(interpolation="pchip"), raw=raw, out=out, only=["crowds_zara01"])
    assert _listing(out) == ["crowds_zara01.json", "crowds_zara01.parquet"]
    assert json.loads((out / "crowds_zara01.json").read_text())["interpolation"] == "pchip"


def test_unknown_scene_writes_nothing(tmp_path, raw):
    out = tmp_path / "scenes"
    with pytest.raises(InputError, match=r"scene\(s\) \['students004'\] not registered in data.scenes"):
        stage.run(_params(), raw=raw, out=out, only=["uni_examples", "students004"])
    assert _listing(out) == []


def test_missing_raw_file(tmp_path):
    with pytest.raises(InputError, match=r"uni_examples.vsp: raw file not found.*socialnav fetch"):
        stage.run(_params(), raw=tmp_path / "raw", out=tmp_path / "scenes", only=["uni_examples"])


def test_checksum_mismatch_writes_nothing(tmp_path, raw):
    path = raw / "students003.vsp"
    path.write_bytes(path.read_bytes().replace(b"70.000000 -35.000000 0", b"71.000000 -35.000000 0", 1))
    out = tmp_path / "scenes"
    with pytest.raises(InputError, match="sha256 mismatch") as err:
        stage.run(_params(), raw=raw, out=out, only=None)
    assert str(path) in str(err.value)
    assert _listing(out) == []  # students001, parsed first, was not written either


def test_broken_file_after_good_ones_writes_nothing(tmp_path, raw, monkeypatch, vsp_text, good_splines):
    """A parse error in the last scene: none of the scenes before it is written."""
    broken = "\r\n".join(vsp_text(good_splines).split("\r\n")[:14])  # ends inside spline 3
    path = raw / "uni_examples.vsp"
    path.write_text(broken)
    registry = {n: s.model_dump() for n, s in default_registry().items()}
    registry["uni_examples"]["sha256"] = hashlib.sha256(broken.encode()).hexdigest()   # pinned to the broken bytes
    params = Params.model_validate({"data": {"scenes": registry, "download": False}})
    out = tmp_path / "scenes"
    with pytest.raises(InputError) as err:
        stage.run(params, raw=raw, out=out, only=["students003", "crowds_zara01", "uni_examples"])
    assert f"{path}:14:" in str(err.value)
    assert _listing(out) == []


def test_rerun_replaces_atomically(tmp_path, raw):
    out = tmp_path / "scenes"
    stage.run(_params(), raw=raw, out=out, only=["uni_examples"])
    first = (out / "uni_examples.parquet").read_bytes()
    stage.run(_params(), raw=raw, out=out, only=["uni_examples"])
    assert (out / "uni_examples.parquet").read_bytes() == first  # deterministic
    assert _listing(out) == ["uni_examples.json", "uni_examples.parquet"]  # no temporary files left


def test_cli_fetch_and_parse(tmp_path, mirror, vsp_text, good_splines):
    runner = CliRunner()
    raw, out = tmp_path / "raw", tmp_path / "scenes"
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump({"data": {"scenes": {"uni_examples": ucy_registry()["uni_examples"].model_dump()},
                                               "download": False},
                                      "features": {"scenes": ["uni_examples"]}, "train": {"scenes": ["uni_examples"]},
                                      "eval": {"datasets": {"uni": ["uni_examples"]}}}))
    res = runner.invoke(app, ["fetch", "--out", str(raw), "--mirror", str(mirror), "--params", str(params)])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["parse", "--raw", str(raw), "--out", str(out), "--params", str(params)])
    assert res.exit_code == 0, res.output
    assert "118 peds" in res.output and (out / "uni_examples.parquet").exists()
    # a bad file: exit code 2 and one message naming the file
    shutil.rmtree(out)
    empty = tmp_path / "empty"
    empty.mkdir()
    res = runner.invoke(app, ["fetch", "--out", str(tmp_path / "raw2"), "--mirror", str(empty),
                              "--params", str(params)])
    assert res.exit_code == 2
    assert "uni_examples.vsp" in res.output + _stderr(res)
    res = runner.invoke(app, ["parse", "--raw", str(empty), "--out", str(out), "--params", str(params)])
    assert res.exit_code == 2 and not out.exists()


def _stderr(res) -> str:
    try:
        return res.stderr
    except ValueError:  # older click: stderr mixed into output
        return ""
