"""Helpers several test folders share (plain functions; fixtures live in the conftest.py files)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from socialnav.artifacts import RunFolder
from socialnav.config import Params
from socialnav.data.scene import Scene
from socialnav.env.replay import EnvParams
from socialnav.features.core import FeatureSet, make_feature_set
from socialnav.io import sha256_file
from socialnav.irl.expert import ExpertData, save_expert
from socialnav.irl.svf import collect_states


@dataclass(frozen=True)
class Setup:
    """A training setup: a scene, its environment constants, a feature set and expert demonstrations."""

    scene: Scene
    env: EnvParams
    features: FeatureSet
    expert: ExpertData


def expert_of(scene: Scene, env: EnvParams, features: FeatureSet, cols: np.ndarray) -> ExpertData:
    """The expert demonstrations of ``cols`` (what the features stage writes, without the file)."""
    tr = collect_states(scene, cols, env, features)
    return ExpertData(scene=scene.name, feature_set=features.name, dim=features.dim, ped_ids=scene.ped_ids[cols],
                      cols=cols, trajectories=tr, svf=tr.svf())


def write_stage_inputs(root: Path, scene: Scene, params: Params, n_expert: int) -> None:
    """What `socialnav train` reads: ``<root>/scenes/<scene>.parquet|.json`` and the risk expert of the
    first ``n_expert`` pedestrians, ``<root>/features/risk/<scene>.npz``."""
    (root / "scenes").mkdir(parents=True, exist_ok=True)
    scene.to_table().to_parquet(root / "scenes" / f"{scene.name}.parquet")
    (root / "scenes" / f"{scene.name}.json").write_text(json.dumps(scene.metadata()))
    env = EnvParams.from_config(params.env, scene.fps)
    fs = make_feature_set("risk", params.features, env)
    cols = np.arange(n_expert)
    save_expert(root / "features" / "risk" / f"{scene.name}.npz", scene.name, "risk", fs.dim, scene.ped_ids[cols],
                cols, collect_states(scene, cols, env, fs))


def same_run_bytes(a: Path, b: Path, files: tuple[str, ...] = ("history.tsv",)) -> None:
    """Two run folders hold the same checkpoints, byte for byte (sha256), and the same ``files``."""
    ra, rb = RunFolder(a), RunFolder(b)
    assert list(ra.checkpoints()) == list(rb.checkpoints())
    pairs = [*zip(ra.checkpoints().values(), rb.checkpoints().values())]
    pairs += [(Path(a) / f, Path(b) / f) for f in files]
    for x, y in pairs:
        assert sha256_file(x) == sha256_file(y), x


def error_line(result) -> str:
    """The one ``error:`` line of a failed CLI command (typer's CliRunner result): exit 2, no traceback."""
    assert result.exit_code == 2, (result.exit_code, result.output, result.exception)
    assert "Traceback" not in result.output
    errors = [ln for ln in result.stderr.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1, result.stderr
    return errors[0]
