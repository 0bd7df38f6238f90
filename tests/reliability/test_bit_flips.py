"""No silent wrong result from a damaged artefact (issue 52, item 1): one bit flipped anywhere in a file a stage
reads either stops the read with an InputError naming the file, or leaves what is read unchanged.

Each kind of artefact a stage reads is swept: an evaluation's episodes.parquet and metrics.json (the benchmark
report and the paired tests read them), a selected.json, a scene parquet and its json, an expert-features .npz
and a recordings index (its sidecar sha256). Before each had a digest, about one flip in seven of an episodes
table changed a number (ped_id, success, spl, min_ttc_s) with exit code 0.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from socialnav.artifacts import EvalFolder, EvalMetrics, RecordingsFolder, ScenesFolder, SeedChoice, Selection
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.errors import InputError
from socialnav.io import write_digest

FLIPS = 160          # random single-bit flips per file (a fixed draw: the same bits every run)


def _flipped_reads(path, read, flips: int = FLIPS, seed: int = 0) -> tuple[int, int]:
    """Flip one bit of ``path`` at a time (restoring it after each); every read must raise InputError or equal
    the undamaged read. Returns (refused, unchanged)."""
    original = path.read_bytes()
    clean = read()
    rng = np.random.default_rng(seed)
    refused = unchanged = 0
    for bit in rng.choice(len(original) * 8, size=min(flips, len(original) * 8), replace=False):
        damaged = bytearray(original)
        damaged[bit // 8] ^= 1 << (bit % 8)
        path.write_bytes(bytes(damaged))
        try:
            got = read()
        except InputError as e:
            assert str(path.name) in str(e), str(e)[:300]
            refused += 1
            continue
        finally:
            path.write_bytes(original)
        _assert_same(got, clean, bit)
        unchanged += 1
    return refused, unchanged


def _assert_same(got, clean, bit) -> None:
    if isinstance(clean, pd.DataFrame):
        pd.testing.assert_frame_equal(got, clean, obj=f"bit {bit}")
    else:
        assert got == clean, f"bit {bit} changed what was read"


def _episodes() -> pd.DataFrame:
    rng = np.random.default_rng(1)
    n = 60
    return pd.DataFrame({"method": "potential_field", "dataset": "zara1", "seed": 0, "scene": "crowds_zara01",
                         "ped_id": np.arange(n) + 100, "success": rng.random(n) < 0.9, "spl": rng.random(n),
                         "min_ttc_s": rng.random(n) * 5})


def _metrics() -> EvalMetrics:
    return EvalMetrics(method="potential_field", dataset="zara1", n_episodes=60, n_rows=60, seeds=(0,),
                       metrics={"success": {"mean": 0.9, "boot_lo": 0.8, "boot_hi": 0.97, "seed_lo": None,
                                            "seed_hi": None, "n_seeds": 1}})


@pytest.fixture
def evaluation(tmp_path) -> EvalFolder:
    folder = EvalFolder(tmp_path / "data/benchmark_eval/zara1/potential_field")
    folder.write(_episodes(), _metrics())
    return folder


def test_every_flip_in_an_episodes_table_is_refused(evaluation):
    refused, unchanged = _flipped_reads(evaluation.episodes_path, evaluation.read_episodes)
    assert refused == FLIPS and unchanged == 0      # a sha256 in the verified metrics.json: every bit counts


def test_every_flip_in_metrics_json_is_refused_or_harmless(evaluation):
    refused, _ = _flipped_reads(evaluation.metrics_path, evaluation.read_metrics)
    assert refused > 0
    refused, _ = _flipped_reads(evaluation.metrics_path, evaluation.read_episodes, flips=60, seed=1)
    assert refused > 0                               # the episodes' digest sits under the json's own


def test_every_flip_in_a_selection_is_refused_or_harmless(tmp_path):
    path = tmp_path / "data/models/irl_risk/selected.json"
    path.parent.mkdir(parents=True)
    Selection(method="irl_risk", select_by="svf_diff", best_seed=1,
              seeds={0: SeedChoice(3, 1.25, 0.5, "a" * 64, "fp0"), 1: SeedChoice(7, 1.1, 0.75, "b" * 64, "fp1")}
              ).write(path)
    refused, _ = _flipped_reads(path, lambda: Selection.read(path, "irl_risk"))
    assert refused > 0


def test_every_flip_in_a_scene_is_refused_or_harmless(tmp_path):
    folder = ScenesFolder(tmp_path / "scenes")
    folder.save(scene_from_tracks([straight_track((0, 0), (1, 0), 40), straight_track((0, 3), (0.5, 0.2), 50)],
                                  starts=[0, 5], name="s"))

    def read():
        scene = folder.load("s")
        return (scene.name, scene.fps, scene.ped_ids.tobytes(), scene.positions.tobytes())

    assert _flipped_reads(folder.parquet("s"), read)[0] == FLIPS
    assert _flipped_reads(folder.parquet("s").with_suffix(".json"), read, flips=80)[0] > 0


def test_every_flip_in_expert_features_is_refused_or_harmless(tmp_path):
    from socialnav.config import Params
    from socialnav.demos.expert import load_expert, save_expert
    from socialnav.demos.svf import collect_states
    from socialnav.env.replay import EnvParams
    from socialnav.features.core import make_feature_set

    scene = scene_from_tracks([straight_track((0, 0), (1, 0), 40), straight_track((0, 3), (0.5, 0.2), 50),
                               straight_track((5, 5), (-1, 0), 30)], starts=[0, 5, 10], name="s")
    params = Params()
    env = EnvParams.from_config(params.env, scene.fps)
    fs = make_feature_set("risk", params.features, env)
    cols = np.arange(3)
    path = tmp_path / "risk" / "s.npz"
    path.parent.mkdir()
    save_expert(path, "s", "risk", fs.dim, scene.ped_ids[cols], cols, collect_states(scene, cols, env, fs))

    def read():
        e = load_expert(path)
        t = e.trajectories
        return (e.scene, e.feature_set, e.dim, e.ped_ids.tobytes(), e.cols.tobytes(), t.states.tobytes(),
                t.weights.tobytes(), t.offsets.tobytes(), e.svf.states.tobytes(), e.svf.mass.tobytes())

    refused, unchanged = _flipped_reads(path, read)
    # Every member's CRC-32 refuses a flip in its data; a flip in a zip header's time or attribute fields reads
    # the same arrays (checked above), so some flips are harmless, none is silent.
    assert refused > FLIPS // 2 and refused + unchanged == FLIPS


def test_every_flip_in_a_recordings_index_is_refused(tmp_path):
    folder = RecordingsFolder(tmp_path / "data/recordings/orca/zara1")
    folder.path.mkdir(parents=True)
    pd.DataFrame({"file": ["a.rrd", "b.rrd"], "ped_id": [1, 2]}).to_parquet(folder.index_path, index=False)
    write_digest(folder.index_path)
    refused, unchanged = _flipped_reads(folder.index_path, folder.read_index, flips=80)
    assert refused == 80 and unchanged == 0
