"""End to end through the CLI: `socialnav train` (two seeds) then `socialnav select`, on a tiny students003 run."""

from __future__ import annotations

import pytest
import yaml
from typer.testing import CliRunner

from pipeline.cli import app
from socialnav.artifacts import MethodModels, Selection
from socialnav.config import Params
from socialnav.rl.checkpoint import load_policy
from tests.support import write_stage_inputs


@pytest.fixture(scope="module")
def stage_inputs(tmp_path_factory, mirror):
    """Parsed students003 scene, risk expert npz (first 20 pedestrians) and a tiny params.yaml."""
    from socialnav.data.vsp import load_vsp_scene

    root = tmp_path_factory.mktemp("train_stage")
    params = Params.model_validate({
        "train": {"max_peds": 6, "seeds": [0, 1], "methods": ["irl_risk", "rl_risk"]},
        "irl": {"iterations": 2, "rl_updates_per_iter": 3, "reward_hidden": 32},
        "rl": {"hidden": 32, "n_steps": 8},
    })
    write_stage_inputs(root, load_vsp_scene(mirror / "students003.vsp", "students003", params.data).scene, params, 20)
    (root / "params.yaml").write_text(yaml.safe_dump(params.model_dump(mode="json", by_alias=True)))
    return root


def _invoke(*args):
    result = CliRunner().invoke(app, [str(a) for a in args])
    return result


@pytest.mark.slow
@pytest.mark.parametrize("method", ["irl_risk", "rl_risk"])
def test_train_then_select(stage_inputs, method):
    root = stage_inputs
    trained = MethodModels(root / "models", method)
    for seed in (0, 1):
        run = trained.run(seed)
        r = _invoke("train", "--method", method, "--seed", seed, "--scenes", root / "scenes",
                    "--features", root / "features", "--out", run.path, "--params", root / "params.yaml")
        assert r.exit_code == 0, r.output
        assert list(run.checkpoints()) == [0, 1, 2]
        assert [row["iteration"] for row in run.read_history()] == [0, 1, 2]
        summary = run.read_summary()
        assert summary["method"] == method and summary["seed"] == seed and summary["feature_set"] == "risk"
        assert summary["dims"] == {"features": 66, "state": 68} and summary["n_pedestrians"] == 6
    r = _invoke("select", "--method", method, "--runs", trained.runs, "--out", trained.selection,
                "--params", root / "params.yaml")
    assert r.exit_code == 0, r.output
    sel = Selection.read(trained.selection, method)
    assert sel.method == method and set(sel.seeds) == {0, 1}
    for k, chosen in sel.seeds.items():
        rows = trained.run(k).read_history()
        assert chosen.svf_diff == min(row["svf_diff"] for row in rows)
        policy, reward, meta = load_policy(sel.checkpoints(trained.runs, [k])[k])
        assert meta["iteration"] == chosen.iteration and meta["feature_set"] == "risk"
        assert (reward is None) == (method == "rl_risk")
    assert sel.best_seed == min((0, 1), key=lambda k: sel.seeds[k].svf_diff)


def test_bad_method_and_missing_seeds_are_clean_errors(stage_inputs, tmp_path):
    root = stage_inputs
    r = _invoke("train", "--method", "irl_nope", "--seed", 0, "--scenes", root / "scenes", "--features",
                root / "features", "--out", tmp_path / "x", "--params", root / "params.yaml")
    assert r.exit_code == 2 and "irl_risk" in r.output and "rl_risk" in r.output
    r = _invoke("train", "--method", "irl_sam_gc", "--seed", 0, "--scenes", root / "scenes", "--features",
                root / "features", "--out", tmp_path / "x", "--params", root / "params.yaml")
    assert r.exit_code == 2 and "sam_gc" in r.output and "not found" in r.output
    r = _invoke("select", "--method", "irl_risk", "--runs", tmp_path / "none", "--out", tmp_path / "s.json",
                "--params", root / "params.yaml")
    assert r.exit_code == 2 and "seed_0" in r.output and "seed_1" in r.output and not (tmp_path / "s.json").exists()
