"""The scene registry (data.scenes): any format, free names, validation, pooled training scenes, `scenes`.

Acceptance checks of issue 11 on the real data: students003 registered a second time from its
Social-GAN file agrees with the .vsp scene within 5 cm at the annotated instants and gives the
potential field the same goal-reaching rate within 0.05; the OpenTraj obsmat version (another
metre frame) parses, and runs through features and evaluate end to end on a few pedestrians.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from pipeline import evaluate as evaluate_stage
from pipeline import features as features_stage
from pipeline import fetch as fetch_stage
from pipeline import parse as parse_stage
from pipeline.cli import app
from socialnav.config import ConfigError, Params, SceneSource, eth_registry, load_params, ucy_registry
from socialnav.control.registry import make_controller
from socialnav.data.sources import parse_registered
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.data.text_formats import social_gan_rows
from socialnav.demos.expert import ExpertData, training_set
from socialnav.demos.svf import collect_states
from socialnav.env.replay import EnvParams
from socialnav.errors import InputError
from socialnav.eval.metrics import episode_metrics
from socialnav.eval.rollout import rollout_scene
from socialnav.features.core import make_feature_set


def _params(scenes: dict, **sections) -> Params:
    """Params whose registry is ``scenes`` (every other section pointed at its first scene unless given)."""
    first = next(iter(scenes))
    raw = {"data": {"scenes": scenes, "download": False}, "features": {"scenes": [first]},
           "train": {"scenes": [first]}, "eval": {"datasets": {first: [first]}}}
    for key, value in sections.items():
        raw[key] = {**raw.get(key, {}), **value}
    return Params.model_validate(raw)


def _write(tmp_path, raw: dict):
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


# ----------------------------------------------------------------------------- validation
def test_the_default_registry_is_the_six_pinned_ucy_scenes_and_eths_two():
    reg = Params().data.scenes
    assert list(reg) == ["students001", "students003", "crowds_zara01", "crowds_zara02", "crowds_zara03",
                         "uni_examples", "seq_eth", "seq_hotel"]
    ucy = [reg[n] for n in list(reg)[:6]]
    assert all(s.format == "vsp" and len(s.sha256) == 64 and s.url.endswith("/annotation.vsp") for s in ucy)
    # ETH: obsmat from OpenTraj, pinned; frame indices of 15 fps video (seq_eth) and 25 fps (seq_hotel)
    assert [(reg[n].format, reg[n].file, reg[n].video_fps) for n in ("seq_eth", "seq_hotel")] == [
        ("obsmat", "seq_eth_obsmat.txt", 15.0), ("obsmat", "seq_hotel_obsmat.txt", 25.0)]
    assert reg["seq_eth"].sha256 == "d452ae2185ecb1164c2fdf31e75f6236f4c2ffc02c751a6b2ae921740cbc60d1"
    assert reg["seq_hotel"].sha256 == "2b8577595204a6b780b80258fd50da35adb7293e3e06ad6f8e1b60965e7dde6e"
    assert reg == ucy_registry() | eth_registry() and load_params("params.yaml") == Params()   # params.yaml spells them


@pytest.mark.parametrize("edit, key, match", [
    ({"data": {"scenes": {"x": {"format": "csv", "file": "x.csv"}}}}, "data.scenes.x.format", "vsp"),
    ({"data": {"scenes": {"x": {"format": "social_gan"}}}}, "data.scenes.x", "give file or url"),
    ({"data": {"scenes": {"x": {"format": "vsp", "file": "x.vsp", "frame_step": 10}}}}, "data.scenes.x",
     "frame_step is for frame-indexed"),
    ({"data": {"scenes": {"x": {"format": "obsmat", "file": "o.txt", "pixel_to_metre": {}}}}}, "data.scenes.x",
     "pixel_to_metre is for vsp"),
    ({"data": {"scenes": {"x": {"format": "obsmat", "file": "o.txt", "sha256": "abc"}}}}, "data.scenes.x.sha256",
     "pattern"),
    ({"data": {"scenes": {"a b": {"format": "obsmat", "file": "o.txt"}}}}, "data.scenes", "file name"),
    ({"data": {"scenes": {"x": {"format": "obsmat", "file": "o.txt", "fps": 2.5}}}}, "data.scenes.x.fps",
     "unknown key"),
])
def test_bad_registry_entries_name_their_key(tmp_path, edit, key, match):
    with pytest.raises(ConfigError) as err:
        load_params(_write(tmp_path, edit))
    assert key in str(err.value) and match in str(err.value)


def test_unregistered_scene_names_are_refused_with_the_registered_ones():
    with pytest.raises(ValueError, match=r"eval.datasets.mine: scene\(s\) \['my_walk'\] not registered in "
                                         r"data.scenes \(registered: \['students001', "):
        Params.model_validate({"eval": {"datasets": {"mine": ["my_walk"]}}})
    with pytest.raises(ValueError, match=r"train.scenes: scene\(s\) \['students004'\] not registered"):
        Params.model_validate({"train": {"scenes": ["students004"]}})
    with pytest.raises(ValueError, match=r"train.scenes: \['uni_examples'\] must also be in features.scenes"):
        Params.model_validate({"train": {"scenes": ["uni_examples"]}, "features": {"scenes": ["students003"]}})


def test_the_same_file_registered_twice_warns():
    twice = {"a": {"format": "social_gan", "file": "walk.txt"}, "b": {"format": "social_gan", "file": "walk.txt"}}
    with pytest.warns(UserWarning, match="'b' and 'a' register the same file"):
        _params(twice)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Params()                                      # the defaults register each file once


# ----------------------------------------------------------------------------- formats
@pytest.fixture(scope="module")
def sgan_and_vsp(mirror):
    cfg = Params().data
    vsp = parse_registered("students003", cfg.scenes["students003"], mirror / "students003.vsp", cfg)
    src = SceneSource(format="social_gan", file="students003.txt", frame_step=10)
    sgan = parse_registered("students003_sgan", src, mirror / "students003.txt", cfg)
    return vsp, sgan, social_gan_rows(mirror / "students003.txt")


def test_social_gan_students003_agrees_with_the_vsp_scene_within_5cm(sgan_and_vsp):
    vsp, sgan, rows = sgan_and_vsp
    v, s = vsp.scene, sgan.scene
    assert sgan.provenance["annotation_hz"] == 2.5 and sgan.provenance["frame_step"] == 10
    assert sgan.provenance["pinned"] is False and len(sgan.provenance["sha256"]) == 64
    assert s.n_peds == 434 and v.n_peds == 430          # the .vsp parse drops 4 splines of < 4 control points
    # At every annotated instant where both scenes hold the pedestrian (one gather, no loop).
    pid, frame = rows[:, 1].astype(np.int64), rows[:, 0].astype(np.int64)
    keep = np.isin(pid, v.ped_ids)
    pid, frame = pid[keep], frame[keep]
    cv = np.searchsorted(v.ped_ids, pid)
    cs = np.searchsorted(s.ped_ids, pid)
    tv, ts = frame - v.frame0, frame - s.frame0
    ok = (tv >= 0) & (tv < v.n_frames) & (ts >= 0) & (ts < s.n_frames)
    ok[ok] &= v.present[tv[ok], cv[ok]] & s.present[ts[ok], cs[ok]]
    d = np.hypot(*(v.positions[tv[ok], cv[ok]] - s.positions[ts[ok], cs[ok]]).T)
    assert ok.sum() > 17000 and d.max() < 0.05


def test_the_potential_field_reaches_the_same_goals_on_both(sgan_and_vsp):
    p = Params()
    rates = []
    for parsed in sgan_and_vsp[:2]:
        sc = parsed.scene
        env = EnvParams.from_config(p.env, fps=sc.fps)
        ctrl = make_controller("potential_field", env, p.baselines, p.features)
        tr = rollout_scene(sc, np.arange(sc.n_peds), ctrl, env, p.features, method="potential_field", seed=0,
                           dataset="students003", record_risk=False)
        rates.append(float(episode_metrics(tr, env.dt, p.eval.intimate, p.eval.personal)["success"].mean()))
    assert abs(rates[0] - rates[1]) <= 0.05, rates


def test_obsmat_in_its_own_metre_frame_runs_through_fetch_parse_features_evaluate(tmp_path, mirror, capsys):
    obsmat = mirror / "opentraj_obsmat" / "students03" / "obsmat.txt"
    p = _params({"students03_obsmat": {"format": "obsmat", "file": str(obsmat)}},
                eval={"max_peds": 6, "bootstrap": 20, "drift_segments": [10]}, features={"sets": ["risk"]},
                train={"methods": ["irl_risk"]}, record={"episodes": "none"})
    (f,) = fetch_stage.run(p, out=tmp_path / "raw", mirror=None)
    assert f.source == "file" and not f.pinned
    parse_stage.run(p, raw=tmp_path / "raw", out=tmp_path / "scenes")
    meta = json.loads((tmp_path / "scenes" / "students03_obsmat.json").read_text())
    assert meta["format"] == "obsmat" and meta["n_pedestrians"] == 428 and meta["annotation_hz"] == 2.5
    assert meta["bounds"]["xmin"] < -7 and meta["bounds"]["xmax"] > 9     # another homography than the .vsp's
    assert "428 peds" in capsys.readouterr().out
    features_stage.run(p, "risk", tmp_path / "scenes", tmp_path / "features" / "risk")
    assert (tmp_path / "features" / "risk" / "students03_obsmat.npz").is_file()
    m = evaluate_stage.run(p, "potential_field", "students03_obsmat", tmp_path / "scenes", tmp_path / "eval",
                           progress=False)
    assert m["n_episodes"] == 6 and 0.0 <= m["metrics"]["success"]["mean"] <= 1.0


def test_a_bad_text_file_fails_parse_and_writes_nothing(tmp_path, mirror):
    good = tmp_path / "good.txt"
    good.write_text("0 1 0.0 0.0\n10 1 0.4 0.0\n")
    bad = tmp_path / "bad.txt"
    bad.write_text("0 1 0.0 0.0\n10 1 0.4\n")
    p = _params({"good": {"format": "social_gan", "file": str(good)}, "bad": {"format": "social_gan",
                                                                               "file": str(bad)}})
    fetch_stage.run(p, out=tmp_path / "raw", mirror=None)
    with pytest.raises(InputError, match=r"bad.txt:2: expected 4 columns 'frame ped_id x y', got 3"):
        parse_stage.run(p, raw=tmp_path / "raw", out=tmp_path / "scenes")
    assert not (tmp_path / "scenes").exists()
    bad.write_text("0 1 0.0 0.0\n10 1 0.4 zero\n")
    fetch_stage.run(p, out=tmp_path / "raw", mirror=None)
    with pytest.raises(InputError, match=r"bad.txt:2: expected numbers"):
        parse_stage.run(p, raw=tmp_path / "raw", out=tmp_path / "scenes")
    assert not (tmp_path / "scenes").exists()


def test_a_pinned_text_file_with_other_bytes_is_refused(tmp_path):
    walk = tmp_path / "walk.txt"
    walk.write_text("0 1 0.0 0.0\n10 1 0.4 0.0\n")
    p = _params({"walk": {"format": "social_gan", "file": str(walk), "sha256": "0" * 64}})
    with pytest.raises(InputError, match=r"walk.txt: sha256 .* instead of 00000000"):
        fetch_stage.run(p, out=tmp_path / "raw", mirror=None)
    assert not (tmp_path / "raw" / "walk.txt").exists()


# ----------------------------------------------------------------------------- pooled training scenes
def _two_scenes():
    a = scene_from_tracks([straight_track((0, 0), (1.0, 0), 60), straight_track((5, 0.1), (-1.0, 0), 50)],
                          name="a")
    b = scene_from_tracks([straight_track((0, 0), (0, 1.0), 40), straight_track((0, 4), (0, -1.0), 45),
                           straight_track((2, 2), (0.5, 0.5), 30)], starts=[0, 3, 8], name="b", ped_ids=[1, 2, 7])
    return a, b


def test_pooled_scenes_replay_exactly_the_episodes_of_each_scene():
    p = Params()
    a, b = _two_scenes()
    experts = []
    for sc in (a, b):
        env = EnvParams.from_config(p.env, fps=sc.fps)
        fs = make_feature_set("risk", p.features, env)
        cols = np.arange(sc.n_peds)
        tr = collect_states(sc, cols, env, fs)
        experts.append(ExpertData(scene=sc.name, feature_set="risk", dim=fs.dim, ped_ids=sc.ped_ids, cols=cols,
                                  trajectories=tr, svf=tr.svf()))
    pooled, expert = training_set([a, b], experts, p.env.horizon_factor)
    assert pooled.name == "a+b" and pooled.n_peds == 5 and len(set(pooled.ped_ids.tolist())) == 5
    np.testing.assert_array_equal(expert.cols, [0, 1, 2, 3, 4])
    # The pooled scene's ground-truth episodes give exactly the states of the scenes' own episodes.
    env = EnvParams.from_config(p.env, fps=pooled.fps)
    again = collect_states(pooled, expert.cols, env, make_feature_set("risk", p.features, env))
    np.testing.assert_array_equal(again.states, expert.trajectories.states)
    np.testing.assert_array_equal(again.weights, expert.trajectories.weights)
    np.testing.assert_array_equal(again.offsets, expert.trajectories.offsets)
    assert expert.svf.mass.sum() == pytest.approx(1.0)
    # One scene is trained on as it is.
    assert training_set([a], experts[:1], p.env.horizon_factor) == (a, experts[0])


# ----------------------------------------------------------------------------- the `scenes` command
def test_scenes_command_lists_the_registry_and_what_is_parsed(tmp_path, mirror):
    raw = {"data": {"scenes": {"students003": ucy_registry()["students003"].model_dump(),
                               "mine": {"format": "social_gan", "file": str(mirror / "students001.txt"),
                                        "frame_step": 10}}, "download": False},
           "features": {"scenes": ["students003"]}, "train": {"scenes": ["students003"]},
           "eval": {"datasets": {"mine": ["mine"]}}}
    params = _write(tmp_path, raw)
    runner = CliRunner()
    assert runner.invoke(app, ["fetch", "--out", str(tmp_path / "raw"), "--mirror", str(mirror),
                               "--params", str(params)]).exit_code == 0
    res = runner.invoke(app, ["parse", "--raw", str(tmp_path / "raw"), "--out", str(tmp_path / "scenes"),
                              "--scene", "mine", "--params", str(params)])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["scenes", "--scenes", str(tmp_path / "scenes"), "--params", str(params)])
    assert res.exit_code == 0, res.output
    lines = {ln.split()[0]: ln for ln in res.output.splitlines() if ln.strip()}
    assert "social_gan" in lines["mine"] and "2.5 Hz" in lines["mine"] and "eval:mine" in lines["mine"]
    assert "415" in lines["mine"] and "True" in lines["mine"]               # parsed, 415 pedestrians
    assert "vsp" in lines["students003"] and "train, features" in lines["students003"]
    assert "not parsed yet: ['students003']" in res.output
