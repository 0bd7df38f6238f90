"""Rerun recordings: valid files (``rerun rrd verify``), blueprint inside, atomic writes, index, size."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from socialnav.config import Params
from socialnav.control.registry import make_controller
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env.replay import EnvParams, Reason
from socialnav.eval.metrics import OUTCOMES, episode_metrics
from socialnav.eval.rollout import rollout_scene
from socialnav.eval.trace import EpisodeTrace
from socialnav.viz import recording as rec_mod
from socialnav.viz.recording import recording_name, write_recording, write_recordings

RERUN = Path(sys.executable).parent / "rerun"


def rerun_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(RERUN), *args], capture_output=True, text=True, timeout=60)


@pytest.fixture(scope="module")
def params() -> Params:
    return Params()


@pytest.fixture(scope="module")
def scene():
    """Ped 1 walks +x (the one replaced); ped 2 comes head-on at it; peds 3.. walk in parallel lanes."""
    tracks = [straight_track([0.0, 0.0], [1.0, 0.0], 150), straight_track([6.0, 0.0], [-1.0, 0.0], 150)]
    tracks += [straight_track([0.0, 1.0 + 0.6 * i], [0.8, 0.0], 150) for i in range(18)]
    return scene_from_tracks(tracks, name="students001")


def traces_for(scene, params, method: str, cols=(0, 1)) -> list[EpisodeTrace]:
    env = EnvParams.from_config(params.env, fps=scene.fps)
    ctrl = make_controller(method, env, params.baselines, params.features)
    return rollout_scene(scene, np.asarray(cols), ctrl, env, params.features, method=method, seed=0,
                         dataset="students001")


def hand_trace(n: int = 40, reward: bool = True) -> EpisodeTrace:
    t = np.arange(n + 1)
    pos = np.stack([t * 0.04, np.zeros(n + 1)], axis=1)
    return EpisodeTrace(
        method="irl_risk", seed=3, dataset="students001", scene="students001", ped_id=1, col=0,
        frames=t.astype(np.int64), pos=pos, heading=np.zeros(n + 1), speed=np.full(n + 1, 1.0),
        goal=np.array([5.96, 0.0]), actions=np.full(n, 17, np.int64), in_contact=np.zeros(n + 1, bool),
        min_ped_dist=np.full(n + 1, np.inf), reason=int(Reason.TIMEOUT), horizon=n,
        risk_levels=np.full((n + 1, 16), 2, np.int8), reward=np.linspace(-1, 1, n + 1).astype(np.float32) if reward
        else None)


def test_recording_verifies_and_holds_a_blueprint(tmp_path, scene, params):
    traces = traces_for(scene, params, "keep_course") + traces_for(scene, params, "ground_truth") + [hand_trace()]
    for tr in traces:
        path = tmp_path / recording_name(tr)
        size = write_recording(path, scene, tr, params.env, params.features)
        assert path.stat().st_size == size > 0
        res = rerun_cli("rrd", "verify", str(path))
        assert res.returncode == 0, res.stderr
    stats = rerun_cli("rrd", "stats", str(path))
    assert stats.returncode == 0, stats.stderr
    assert "StoreId(Blueprint" in stats.stdout and "StoreId(Recording" in stats.stdout
    for entity in ("/world/pedestrians", "/world/agent/risk", "/plots/state", "/plots/state/reward", "/events"):
        assert entity + ":" in stats.stdout
    assert not list(tmp_path.glob(".*.tmp"))


def test_collision_course_is_recorded(scene, params):
    (tr,) = traces_for(scene, params, "keep_course", cols=(0,))
    assert tr.in_contact.any()       # ped 2 walks into the agent
    levels = rec_mod.trace_risk_levels(scene, EpisodeTrace(**{**tr.__dict__, "risk_levels": None}), params.features)
    np.testing.assert_array_equal(levels, tr.risk_levels)   # recomputed = the rollout's own
    assert (levels == 0).any()


def test_failure_leaves_no_partial_file(tmp_path, scene, params, monkeypatch):
    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(rec_mod, "log_risk", boom)
    path = tmp_path / "x.rrd"
    with pytest.raises(RuntimeError):
        write_recording(path, scene, hand_trace(), params.env, params.features)
    assert list(tmp_path.iterdir()) == []


def test_bad_data_fails_instead_of_warning(tmp_path, scene, params):
    tr = hand_trace()
    with pytest.raises(ValueError, match=r"EpisodeTrace.reward: expected shape \(41,\), got \(3,\)"):
        EpisodeTrace(**{**tr.__dict__, "reward": np.zeros(3, np.float32)})
    object.__setattr__(tr, "reward", np.zeros(3, np.float32))    # wrong length, past the trace's own check
    with pytest.raises(ValueError, match="same length"):     # strict: rerun raises, never just warns
        write_recording(tmp_path / "bad.rrd", scene, tr, params.env, params.features)
    assert list(tmp_path.iterdir()) == []


def test_size_bound(tmp_path, scene, params):
    """20 pedestrians on screen, known length: fixed part (blueprint, statics) + a per-step budget."""
    (tr,) = traces_for(scene, params, "ground_truth", cols=(0,))
    n = tr.n_steps
    assert n > 100                   # it walks to its goal (0.3 m early)
    size = write_recording(tmp_path / "a.rrd", scene, tr, params.env, params.features)
    assert size < 80_000 + 350 * n, size     # ~124 KB: blueprint and statics ~70 KB, then ~400 B per step


def test_index_outcome_is_the_episodes_tables(tmp_path, scene, params):
    # Same words as the metrics (success, goal_after_collision, collision, timeout), without the join too.
    traces = traces_for(scene, params, "keep_course", cols=(0, 1, 2)) + [hand_trace()]
    env = EnvParams.from_config(params.env, fps=scene.fps)
    episodes = episode_metrics(traces, env.dt, params.eval.intimate, params.eval.personal)
    rows = pd.DataFrame([rec_mod.index_row(t, recording_name(t)) for t in traces])
    assert rows["outcome"].tolist() == episodes["outcome"].tolist()
    assert rows["contact_events"].tolist() == episodes["collisions"].tolist()
    assert rows["outcome"].tolist() == ["goal_after_collision", "goal_after_collision", "success", "timeout"]
    index = write_recordings(tmp_path / "rec", traces, {"students001": scene}, None, params.env, params.features)
    assert index["outcome"].iloc[0] == "goal_after_collision"     # collisions first
    assert set(index["outcome"]) <= set(OUTCOMES)


def test_write_recordings_index(tmp_path, scene, params):
    traces = traces_for(scene, params, "keep_course", cols=(0, 1, 2)) + [hand_trace()]
    episodes = pd.DataFrame([{"method": t.method, "seed": t.seed, "dataset": t.dataset, "scene": t.scene,
                              "ped_id": t.ped_id, "path_length": float(i)} for i, t in enumerate(traces)])
    out = tmp_path / "rec"
    index = write_recordings(out, traces, {"students001": scene}, episodes, params.env, params.features)
    assert len(index) == len(traces)
    assert sorted(index["file"]) == sorted(p.name for p in out.glob("*.rrd"))
    assert (out / "index.parquet").exists()
    pd.testing.assert_frame_equal(pd.read_parquet(out / "index.parquet"), index, check_dtype=False)
    for row in index.itertuples():
        assert f"__seed{row.seed}__" in row.file and row.file.endswith(f"__ped{row.ped_id}.rrd")
        assert row.file.startswith(f"{row.method}__{row.dataset}__")
        assert row.path_length == next(i for i, t in enumerate(traces) if recording_name(t) == row.file)
    # collisions first, then other failures
    assert index["collided"].iloc[0] and not index["collided"].iloc[-1]
    coll = index["collided"].to_numpy()
    assert (np.diff(coll.astype(int)) <= 0).all()
    for f in index["file"]:
        assert rerun_cli("rrd", "verify", str(out / f)).returncode == 0


def test_write_recordings_is_atomic(tmp_path, scene, params, monkeypatch):
    out = tmp_path / "rec"
    out.mkdir()
    (out / "old.txt").write_text("keep me")
    traces = traces_for(scene, params, "keep_course", cols=(0, 1))
    calls = []
    real = rec_mod.write_recording

    def second_fails(path, *a):
        calls.append(path)
        if len(calls) == 2:
            raise RuntimeError("boom")
        return real(path, *a)

    monkeypatch.setattr(rec_mod, "write_recording", second_fails)
    with pytest.raises(RuntimeError):
        write_recordings(out, traces, {"students001": scene}, None, params.env, params.features)
    assert [p.name for p in tmp_path.iterdir()] == ["rec"]
    assert [p.name for p in out.iterdir()] == ["old.txt"]


def test_duplicate_names_rejected(tmp_path, scene, params):
    tr = hand_trace()
    with pytest.raises(ValueError, match="same recording"):
        write_recordings(tmp_path / "r", [tr, tr], {"students001": scene}, None, params.env, params.features)


def test_record_command(tmp_path, scene, params):
    from pipeline import record

    scenes = tmp_path / "scenes"
    scenes.mkdir()
    scene.to_table().to_parquet(scenes / "students001.parquet")
    (scenes / "students001.json").write_text(json.dumps(scene.metadata()))
    path = record.run(params, method="keep_course", dataset="students001", ped=2, seed=0, scene=None,
                      scenes=scenes, models=tmp_path / "models", out=tmp_path / "out")
    assert path.name == "keep_course__students001__seed0__students001__ped2.rrd"
    assert rerun_cli("rrd", "verify", str(path)).returncode == 0
    from socialnav.errors import InputError

    with pytest.raises(InputError, match="no pedestrian with id 99"):
        record.run(params, method="ground_truth", dataset="students001", ped=99, seed=0, scene=None,
                   scenes=scenes, models=tmp_path / "models", out=tmp_path / "out")
