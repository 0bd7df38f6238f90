"""Episode recordings: valid files (``rerun rrd verify``) that hold only their episode, in the scene's
recording; deterministic, atomic, small; the index; the scene layer; the `record` command."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from socialnav.artifacts import RECORDINGS_INDEX_COLUMNS, ScenesFolder
from socialnav.config import Params
from socialnav.control.registry import make_controller
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env.replay import EnvParams, Reason
from socialnav.eval.metrics import OUTCOMES, episode_metrics
from socialnav.eval.rollout import rollout_scene
from socialnav.eval.trace import EpisodeTrace
from socialnav.viz import episode as episode_mod
from socialnav.viz.episode import EpisodeWriter, recording_name, write_recording
from socialnav.viz.layout import agent_path, plot_path
from socialnav.viz.scene_layer import write_scene_layer, write_scene_layers
from socialnav.viz.writer import write_recordings

RERUN = Path(sys.executable).parent / "rerun"


def rerun_cli(*args: str) -> subprocess.CompletedProcess:
    from socialnav.viz.rrd import rerun_env  # Rerun's usage analytics off

    return subprocess.run([str(RERUN), *args], capture_output=True, text=True, timeout=60, env=rerun_env())


def chunks(path: Path) -> dict[str, set[str]]:
    """``{entity path: data columns}`` of a file (``rerun rrd print``)."""
    out = rerun_cli("rrd", "print", str(path))
    assert out.returncode == 0, out.stderr
    found: dict[str, set[str]] = {}
    for entity, cols in re.findall(r"- (/\S+) - data columns: \[([^\]]*)\]", out.stdout):
        found.setdefault(entity, set()).update(cols.split())
    return found


def stores(path: Path) -> str:
    out = rerun_cli("rrd", "stats", str(path))
    assert out.returncode == 0, out.stderr
    return " ".join(re.findall(r"StoreId\([^)]*\)", out.stdout))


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


def expected_panels(tr: EpisodeTrace) -> set[str]:
    return {"distance", "speed", "turn"} | ({"action"} if tr.method != "ground_truth" else set()) | (
        {"reward"} if tr.reward is not None else set())


def test_episode_file_holds_only_its_episode_in_the_scenes_recording(tmp_path, scene, params):
    traces = traces_for(scene, params, "keep_course", cols=(0,)) + traces_for(scene, params, "ground_truth",
                                                                              cols=(0,)) + [hand_trace()]
    with EpisodeWriter(params.env, params.features) as writer:
        paths = []
        for tr in traces:
            path = tmp_path / recording_name(tr)
            assert writer.write(path, scene, tr) == path.stat().st_size > 0
            paths.append(path)
    res = rerun_cli("rrd", "verify", *map(str, paths))
    assert res.returncode == 0, res.stderr
    for tr, path in zip(traces, paths):
        # Pooled with the scene layer: same application and recording id; no blueprint of its own.
        assert stores(path).count('StoreId(Recording, "socialnav", "students001")') >= 1
        assert "Blueprint" not in stores(path)
        found = chunks(path)
        base = "/" + agent_path(tr.method, tr.seed, tr.ped_id)
        # On its own it shows the agent (pose, body, heading), the risk sectors, the goal and ground truth;
        # the agent's one chunk also carries the events log.
        assert {"Transform3D:translation", "Transform3D:quaternion", "LineStrips2D:colors", "LineStrips2D:strips",
                "TextLog:text"} <= found[base + "/agent"]
        assert len(found) == 2 + len(expected_panels(tr))          # the path, the agent, one entity per panel
        assert "LineStrips2D:strips" in found[base]        # its path, the ground truth and the goal circle
        assert not any(e.startswith("/world/crowd") for e in found)     # the crowd is the scene layer's
        panels = {e.split("/")[2] for e in found if e.startswith("/plots/")}
        assert panels == expected_panels(tr), (tr.method, panels)
        assert "/" + plot_path("speed", tr.method, tr.seed, tr.ped_id) in found
    assert not list(tmp_path.glob(".*.tmp"))


def test_same_episode_same_content(tmp_path, scene, params):
    # Row and chunk ids come from the file name (socialnav.viz.rrd): same name, same bytes; another name,
    # the same data under other ids.
    (tr,) = traces_for(scene, params, "keep_course", cols=(1,))
    write_recording(tmp_path / "a.rrd", scene, tr, params.env, params.features)
    write_recording(tmp_path / "b.rrd", scene, tr, params.env, params.features)
    (tmp_path / "same").mkdir()
    write_recording(tmp_path / "same" / "a.rrd", scene, tr, params.env, params.features)
    assert (tmp_path / "a.rrd").read_bytes() == (tmp_path / "same" / "a.rrd").read_bytes()
    assert rerun_cli("rrd", "compare", str(tmp_path / "a.rrd"), str(tmp_path / "b.rrd")).returncode == 0
    (other,) = traces_for(scene, params, "keep_course", cols=(2,))
    write_recording(tmp_path / "c.rrd", scene, other, params.env, params.features)
    assert rerun_cli("rrd", "compare", str(tmp_path / "a.rrd"), str(tmp_path / "c.rrd")).returncode != 0


def test_collision_course_is_recorded(scene, params):
    (tr,) = traces_for(scene, params, "keep_course", cols=(0,))
    assert tr.in_contact.any()       # ped 2 walks into the agent
    levels = episode_mod.trace_risk_levels(scene, EpisodeTrace(**{**tr.__dict__, "risk_levels": None}), params.features)
    np.testing.assert_array_equal(levels, tr.risk_levels)   # recomputed = the rollout's own
    assert (levels == 0).any()


def test_failure_leaves_no_partial_file_and_nothing_for_the_next(tmp_path, scene, params, monkeypatch):
    real = episode_mod.log_plots

    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    with EpisodeWriter(params.env, params.features) as writer:
        monkeypatch.setattr(episode_mod, "log_plots", boom)
        with pytest.raises(RuntimeError):
            writer.write(tmp_path / "x.rrd", scene, hand_trace())
        assert list(tmp_path.iterdir()) == []
        monkeypatch.setattr(episode_mod, "log_plots", real)
        (tr,) = traces_for(scene, params, "keep_course", cols=(2,))
        writer.write(tmp_path / "y.rrd", scene, tr)
    # The failed episode's rows (ped 1, irl_risk) never reach the next file.
    assert not any("ped1" in e or "irl_risk" in e for e in chunks(tmp_path / "y.rrd"))


def test_bad_data_fails_instead_of_warning(tmp_path, scene, params):
    tr = hand_trace()
    with pytest.raises(ValueError, match=r"EpisodeTrace.reward: expected shape \(41,\), got \(3,\)"):
        EpisodeTrace(**{**tr.__dict__, "reward": np.zeros(3, np.float32)})
    object.__setattr__(tr, "reward", np.zeros(3, np.float32))    # wrong length, past the trace's own check
    with pytest.raises((ValueError, IndexError)):
        write_recording(tmp_path / "bad.rrd", scene, tr, params.env, params.features)
    assert list(tmp_path.iterdir()) == []


def test_size_bound(tmp_path, scene, params):
    """Known length: a fixed part (~10 chunks of schema, and their footer entries) + a per-step budget."""
    (tr,) = traces_for(scene, params, "ground_truth", cols=(0,))
    n = tr.n_steps
    assert n > 100                   # it walks to its goal (0.3 m early)
    size = write_recording(tmp_path / "a.rrd", scene, tr, params.env, params.features)
    assert size < 28_000 + 30 * n, size     # ~26 KB for 142 steps


def test_index_outcome_is_the_episodes_tables(tmp_path, scene, params):
    # Same words as the metrics (success, goal_after_collision, collision, timeout), without the join too.
    traces = traces_for(scene, params, "keep_course", cols=(0, 1, 2)) + [hand_trace()]
    env = EnvParams.from_config(params.env, fps=scene.fps)
    episodes = episode_metrics(traces, env.dt, params.eval.intimate, params.eval.personal)
    rows = pd.DataFrame([episode_mod.index_row(t, recording_name(t)) for t in traces])
    assert tuple(rows.columns) == RECORDINGS_INDEX_COLUMNS      # the contract's columns, in its order
    assert rows["outcome"].tolist() == episodes["outcome"].tolist()
    assert rows["contact_events"].tolist() == episodes["collisions"].tolist()
    assert rows["outcome"].tolist() == ["goal_after_collision", "goal_after_collision", "success", "timeout"]
    assert rows["first_frame"].tolist() == [int(t.frames[0]) for t in traces]
    assert rows["has_reward"].tolist() == [False, False, False, True]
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
    pd.testing.assert_frame_equal(pd.read_parquet(out / "index.parquet"), index, check_dtype=False)
    for row in index.itertuples():
        assert f"__seed{row.seed}__" in row.file and row.file.endswith(f"__ped{row.ped_id}.rrd")
        assert row.file.startswith(f"{row.method}__{row.dataset}__")
        assert row.path_length == next(i for i, t in enumerate(traces) if recording_name(t) == row.file)
    coll = index["collided"].to_numpy()
    assert coll[0] and not coll[-1] and (np.diff(coll.astype(int)) <= 0).all()   # collisions first
    assert rerun_cli("rrd", "verify", *[str(out / f) for f in index["file"]]).returncode == 0


def test_write_recordings_is_atomic(tmp_path, scene, params, monkeypatch):
    out = tmp_path / "rec"
    out.mkdir()
    (out / "old.txt").write_text("keep me")
    traces = traces_for(scene, params, "keep_course", cols=(0, 1))
    real = EpisodeWriter.write

    def second_fails(self, path, *a, **k):
        if path.name == recording_name(traces[1]):
            raise RuntimeError("boom")
        return real(self, path, *a, **k)

    monkeypatch.setattr(EpisodeWriter, "write", second_fails)
    with pytest.raises(RuntimeError):
        write_recordings(out, traces, {"students001": scene}, None, params.env, params.features)
    assert [p.name for p in tmp_path.iterdir()] == ["rec"]
    assert [p.name for p in out.iterdir()] == ["old.txt"]


def test_duplicate_names_rejected(tmp_path, scene, params):
    tr = hand_trace()
    with pytest.raises(ValueError, match="same recording"):
        write_recordings(tmp_path / "r", [tr, tr], {"students001": scene}, None, params.env, params.features)


def test_scene_layer(tmp_path, scene, params):
    path = tmp_path / "students001.rrd"
    size = write_scene_layer(path, scene, params.env)
    assert size == path.stat().st_size
    assert rerun_cli("rrd", "verify", str(path)).returncode == 0
    assert 'StoreId(Recording, "socialnav", "students001")' in stores(path) and "Blueprint" not in stores(path)
    found = chunks(path)
    assert {f"/world/crowd/{int(p)}" for p in scene.ped_ids} <= set(found)   # every pedestrian, replaced or not
    assert {"Points2D:positions", "Arrows2D:vectors"} <= found["/world/crowd/1"]
    assert not any(e.startswith(("/world/episodes", "/plots")) for e in found)
    (tmp_path / "layers").mkdir()
    (tmp_path / "layers" / "stale.rrd").write_text("x")
    assert list(write_scene_layers(tmp_path / "layers", [scene], params.env)) == ["students001.rrd"]
    assert [p.name for p in (tmp_path / "layers").iterdir()] == ["students001.rrd"]     # replaced whole


def test_record_command(tmp_path, scene, params):
    from pipeline import record
    from socialnav.errors import InputError

    scenes = tmp_path / "scenes"
    ScenesFolder(scenes).save(scene)
    path = record.run(params, method="keep_course", dataset="students001", ped=2, seed=0, scene=None,
                      scenes=scenes, models=tmp_path / "models", out=tmp_path / "out")
    assert path.name == "keep_course__students001__seed0__students001__ped2.rrd"
    assert rerun_cli("rrd", "verify", str(path)).returncode == 0
    with pytest.raises(InputError, match="no pedestrian with id 99"):
        record.run(params, method="ground_truth", dataset="students001", ped=99, seed=0, scene=None,
                   scenes=scenes, models=tmp_path / "models", out=tmp_path / "out")
    with pytest.raises(InputError, match="unknown dataset"):
        record.scene_layers(params, "nowhere", scenes, tmp_path / "layers")
    # The record_scenes stage's command line.
    from typer.testing import CliRunner

    from pipeline.cli import app

    res = CliRunner().invoke(app, ["record", "--scene-layer", "--dataset", "students001", "--scenes", str(scenes),
                                   "--out", str(tmp_path / "layers")])
    assert res.exit_code == 0, res.output
    assert [p.name for p in (tmp_path / "layers").iterdir()] == ["students001.rrd"]
    res = CliRunner().invoke(app, ["record", "--dataset", "students001", "--scenes", str(scenes)])
    assert res.exit_code == 2 and "give --method and --ped" in res.output


def _slow_batch(folder, items):
    import time
    (Path(folder) / "started").write_text("")
    time.sleep(300)                      # a batch that a starved, lower-priority writer would take minutes over
    return []


def test_a_failure_ends_the_writer_instead_of_waiting_for_its_batch(tmp_path, params, monkeypatch):
    import time

    from socialnav.viz import writer as writer_mod

    monkeypatch.setattr(writer_mod, "_write_batch", _slow_batch)     # the writer process is forked after this
    out = tmp_path / "rec"
    start = time.monotonic()
    with pytest.raises(RuntimeError, match="interrupted"):
        with writer_mod.RecordingsWriter(out, {}, params.env, params.features, processes=1) as w:
            w.submit([])
            while not list(tmp_path.rglob("started")):
                time.sleep(0.05)
            raise RuntimeError("interrupted")
    assert time.monotonic() - start < 60          # not the batch's 300 s
    assert list(tmp_path.iterdir()) == []         # the temporary folder went with it
