"""Identical inputs give identical bytes (issue 23, item 6).

- ``.rrd`` files: rerun 0.41 stamps chunks, rows and store infos with wall-clock ids and writes its
  footer in hash-map order; the recordings here are written twice (in two processes, and twice in
  one) and must have the same sha256, stay valid for ``rerun rrd verify`` and readable through the
  footer's manifest (``rerun.chunk.RrdReader(...).store()``).
- An evaluation rerun with the same inputs writes the same recordings folder (index ``bytes`` too),
  so DVC does not rerun the report.
- ``train.num_threads`` changes the checkpoint bytes, so it is in the train stage's DVC params and in
  the run fingerprint (a resume with another value starts afresh instead of mixing).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

from socialnav.config import Params
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.io import sha256_file

ROOT = Path(__file__).resolve().parents[2]
RERUN = Path(sys.executable).parent / "rerun"

WRITE = """
import sys
from pathlib import Path
import numpy as np
from socialnav.config import Params
from socialnav.control.registry import make_controller
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env.replay import EnvParams
from socialnav.eval.rollout import rollout_scene
from socialnav.viz.episode import EpisodeWriter, recording_name
from socialnav.viz.scene_layer import write_scene_layer

out = Path(sys.argv[1])
p = Params()
tracks = [straight_track([0.0, 0.0], [1.0, 0.0], 120), straight_track([5.0, 0.1], [-1.0, 0.0], 120)]
tracks += [straight_track([0.0, 1.0 + 0.7 * i], [0.8, 0.0], 100) for i in range(6)]
scene = scene_from_tracks(tracks, starts=[0, 0] + [3 * i for i in range(6)], name="students001")
env = EnvParams.from_config(p.env, fps=scene.fps)
ctrl = make_controller("keep_course", env, p.baselines, p.features)
traces = rollout_scene(scene, np.arange(3), ctrl, env, p.features, method="keep_course", seed=0,
                       dataset="students001")
with EpisodeWriter(p.env, p.features) as writer:
    for tr in traces:
        writer.write(out / recording_name(tr), scene, tr)
    writer.write(out / "again.rrd", scene, traces[0])     # the same stream, reused
write_scene_layer(out / "students001.rrd", scene, p.env)
"""


def _write(folder: Path) -> dict[str, str]:
    folder.mkdir(parents=True)
    res = subprocess.run([sys.executable, "-c", WRITE, str(folder)], capture_output=True, text=True, timeout=300,
                         cwd=ROOT)
    assert res.returncode == 0, res.stderr[-3000:]
    return {p.name: sha256_file(p) for p in sorted(folder.glob("*.rrd"))}


def test_the_same_recordings_written_twice_have_the_same_bytes(tmp_path):
    a, b = _write(tmp_path / "a"), _write(tmp_path / "b")
    assert len(a) == 5 and a == b
    from socialnav.viz.rrd import rerun_env

    res = subprocess.run([str(RERUN), "rrd", "verify", *map(str, sorted((tmp_path / "a").glob("*.rrd")))],
                         capture_output=True, text=True, timeout=120, env=rerun_env())
    assert res.returncode == 0, res.stdout + res.stderr
    from rerun.chunk import RrdReader

    ids: dict[str, str] = {}
    for path in sorted((tmp_path / "a").glob("*.rrd")):     # the footer's manifest still reads
        chunks = list(RrdReader(path).store().stream())
        assert chunks, path
        for c in chunks:                   # ids come from the file name: files the viewer pools never share one
            assert ids.setdefault(c.id, path.name) == path.name, (c.id, path.name, ids[c.id])


def test_an_evaluation_rerun_writes_the_same_recordings_folder(tmp_path):
    from pipeline import evaluate
    from socialnav.artifacts import ScenesFolder

    tracks = [straight_track([0.0, 0.0], [1.0, 0.0], 80), straight_track([4.0, 0.0], [-1.0, 0.0], 80),
              straight_track([0.0, 2.0], [0.9, 0.0], 60)]
    ScenesFolder(tmp_path / "scenes").save(scene_from_tracks(tracks, name="students003"))
    params = Params.model_validate({"eval": {"datasets": {"tiny": ["students003"]}, "bootstrap": 20,
                                             "drift_segments": [10]}})
    digests = []
    for run in ("one", "two"):
        rec = tmp_path / run / "rec"
        evaluate.run(params, "social_force", "tiny", tmp_path / "scenes", tmp_path / run / "eval", recordings=rec,
                     progress=False)
        digests.append({p.name: sha256_file(p) for p in sorted(rec.iterdir())})
    assert len(digests[0]) == 5 and digests[0] == digests[1]          # 3 episodes, index.parquet and its .sha256


def test_num_threads_is_a_train_param_and_part_of_the_fingerprint():
    from socialnav.config import run_fingerprint as fingerprint

    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    assert "train.num_threads" in stages["method_params"]["params"]   # the train stages depend on its files
    one = Params.model_validate({"train": {"num_threads": 1}})
    two = Params.model_validate({"train": {"num_threads": 2}})
    assert fingerprint(one, "irl_risk", 0) != fingerprint(two, "irl_risk", 0)


def test_the_footer_checksum_is_the_one_rerun_writes(tmp_path):
    import struct

    import rerun as rr

    from socialnav.viz.rrd import FOOTER_SEED, xxh32

    assert xxh32(b"") == 0x02CC5D05 and xxh32(b"a") == 0x550D7456           # xxHash32's published values
    rec = rr.RecordingStream("socialnav", recording_id="check")
    rec.save(tmp_path / "plain.rrd")
    rec.log("x", rr.Points2D(np.zeros((40, 2))))
    rec.flush()
    rec.disconnect()
    data = (tmp_path / "plain.rrd").read_bytes()
    offset, length, checksum = struct.unpack_from("<QQI", data, len(data) - 32)
    assert data[-12:-4] == b"RRF2FOOT" and xxh32(data[offset:offset + length], FOOTER_SEED) == checksum
