"""Helpers several test folders share (plain functions; fixtures live in the conftest.py files)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from socialnav.artifacts import RunFolder, ScenesFolder
from socialnav.config import Params
from socialnav.data.scene import Scene
from socialnav.demos.expert import ExpertData, save_expert
from socialnav.demos.svf import collect_states
from socialnav.env.replay import EnvParams
from socialnav.features.core import FeatureSet, make_feature_set
from socialnav.io import sha256_file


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
    folder = ScenesFolder(root / "scenes")
    folder.save(scene)
    env = EnvParams.from_config(params.env, scene.fps)
    fs = make_feature_set("risk", params.features, env)
    cols = np.arange(n_expert)
    save_expert(root / "features" / "risk" / f"{scene.name}.npz", scene.name, "risk", fs.dim, scene.ped_ids[cols],
                cols, collect_states(scene, cols, env, fs), scene_sha256=folder.sha256(scene.name))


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


def write_trained_run(runs: Path, method: str, seed: int, svf_diff: list[float], fingerprint: str = "test-run",
                      hidden: int = 16, goal_rate: list[float] | None = None,
                      columns: dict[str, list[float]] | None = None) -> RunFolder:
    """A finished run folder as `socialnav train` leaves it, of small untrained nets (for the stages after training):
    ``run.json``, checkpoints ``0 .. len(svf_diff) - 1`` with their history rows, ``history.tsv``. ``columns``: a
    trainer's own history columns (``bc_val_loss``, ...), one value per iteration."""
    import torch

    from socialnav.artifacts import run_folder
    from socialnav.config import feature_set_of
    from socialnav.methods import method_spec
    from socialnav.rl.checkpoint import FORMAT, save_checkpoint
    from socialnav.rl.networks import PolicyNet, RewardNet

    fs = feature_set_of(method)
    dim = make_feature_set(fs, Params().features, EnvParams.from_config(Params().env, 25.0)).dim
    run = run_folder(runs, seed)
    torch.manual_seed(seed)
    policy, reward = PolicyNet(dim, hidden), RewardNet(dim + 2, hidden // 2)
    goals = [0.1] * len(svf_diff) if goal_rate is None else goal_rate
    rows = [{"iteration": k, "svf_diff": float(v), "mean_return": -float(v), "goal_rate": float(g),
             "collision_rate": 0.1, "timeout_rate": 0.5, "solver_policy_loss": 0.1, "solver_value_loss": 0.2,
             "solver_entropy": 3.5} for k, (v, g) in enumerate(zip(svf_diff, goals))]
    for name, values in (columns or {}).items():
        for row, value in zip(rows, values, strict=True):
            row[name] = float(value)
    for row in rows:
        save_checkpoint(run.checkpoint(row["iteration"]), {
            "format": FORMAT, "method": method, "seed": seed, "feature_set": fs,
            "dims": {"features": dim, "state": dim + 2},
            "hidden": {"policy": hidden, "reward": hidden // 2, "reward_output": "tanh"},
            "fingerprint": fingerprint, "row": row, "iteration": row["iteration"], "policy": policy.state_dict(),
            "reward": reward.state_dict() if method_spec(method).learns_reward else None})
    run.write_history(rows)
    run.write_summary(summary_json(method, seed, len(rows) - 1, fingerprint, dims={"features": dim, "state": dim + 2},
                                   hidden={"policy": hidden, "reward": hidden // 2, "reward_output": "tanh"}))
    return run


def summary_json(method: str, seed: int, iterations: int, fingerprint: str, **fields) -> dict:
    """A ``run.json`` (``socialnav.artifacts.RunSummary``) of a run of ``method`` made by hand; ``fields`` replace
    its defaults (no params: every seed of a test method has the same)."""
    from socialnav.config import feature_set_of

    return {"method": method, "seed": seed, "feature_set": feature_set_of(method), "scenes": ["students003"],
            "dims": {}, "hidden": {}, "n_pedestrians": 0, "iterations": iterations, "params": {},
            "fingerprint": fingerprint, **fields}


def select_runs(runs: Path, method: str, seeds: list[int], out: Path | None = None):
    """The Selection ``socialnav select`` makes of these runs (by svf_diff), written to ``out`` when given."""
    from socialnav.artifacts import run_folder
    from socialnav.selection.rules import select

    selection = select(method, {k: run_folder(runs, k) for k in seeds}, "svf_diff")
    if out is not None:
        selection.write(out)
    return selection


def write_recorded_run(root: Path) -> Path:
    """``root``: a tiny dataset ``tiny`` (three straight walkers in scene students003) evaluated with social_force,
    its episode recordings under ``rec/social_force/tiny`` and its scene layer under ``rec/scenes/tiny``;
    ``params.yaml`` beside them. Through the CLI, as a user would."""
    import yaml
    from typer.testing import CliRunner

    from pipeline.cli import app
    from socialnav.data.synthetic import scene_from_tracks, straight_track

    tracks = [straight_track((0, 0), (1, 0), 60), straight_track((4, 0.1), (-1, 0), 60),
              straight_track((0, 2), (0.9, 0.0), 50)]
    ScenesFolder(root / "scenes").save(scene_from_tracks(tracks, name="students003"))
    (root / "params.yaml").write_text(yaml.safe_dump({"eval": {"datasets": {"tiny": ["students003"]},
                                                              "bootstrap": 20, "drift_segments": [10]}}))
    for args in (["evaluate", "--method", "social_force", "--dataset", "tiny", "--scenes", root / "scenes", "--out",
                  root / "eval", "--recordings", root / "rec" / "social_force" / "tiny"],
                 ["record", "--scene-layer", "--dataset", "tiny", "--scenes", root / "scenes", "--out",
                  root / "rec" / "scenes" / "tiny"]):
        r = CliRunner().invoke(app, [str(a) for a in [*args, "--params", root / "params.yaml"]],
                               env={"NO_COLOR": "1"})
        assert r.exit_code == 0, r.output
    return root
