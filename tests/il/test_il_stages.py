"""The imitation learners through the CLI: `socialnav train` (two seeds), `socialnav select` by each method's
own rule, and an evaluation that records AIRL's learned reward."""

from __future__ import annotations

import pytest
import yaml
from typer.testing import CliRunner

from pipeline.cli import app
from socialnav.artifacts import MethodModels, ScenesFolder, Selection
from socialnav.config import Params, iterations_of, run_fingerprint
from socialnav.eval.evaluate import evaluate_method
from socialnav.methods import method_spec
from socialnav.rl.checkpoint import load_policy
from socialnav.selection.rules import best_row, rule
from tests.support import write_stage_inputs

PARAMS = {
    "train": {"max_peds": 6, "seeds": [0, 1], "methods": ["bc_risk", "gail_risk", "airl_risk"]},
    "bc": {"epochs": 3, "batch_size": 32, "patience": 5},
    "gail": {"iterations": 1, "rl_updates_per_iter": 2, "disc_hidden": 16},
    "airl": {"iterations": 1, "rl_updates_per_iter": 2, "reward_hidden": 16, "shaping_hidden": 16},
    "rl": {"hidden": 32, "n_steps": 4},
}


@pytest.fixture(scope="module")
def stage_inputs(tmp_path_factory, mirror):
    from socialnav.data.vsp import load_vsp_scene

    root = tmp_path_factory.mktemp("il_train_stage")
    params = Params.model_validate(PARAMS)
    write_stage_inputs(root, load_vsp_scene(mirror / "students003.vsp", "students003", params.data).scene, params, 20)
    (root / "params.yaml").write_text(yaml.safe_dump(params.model_dump(mode="json", by_alias=True)))
    return root, params


def _invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.mark.slow
@pytest.mark.parametrize("method", ["bc_risk", "gail_risk", "airl_risk"])
def test_train_then_select_by_the_methods_own_rule(stage_inputs, method):
    root, params = stage_inputs
    trained = MethodModels(root / "models", method)
    for seed in (0, 1):
        run = trained.run(seed)
        r = _invoke("train", "--method", method, "--seed", seed, "--scenes", root / "scenes",
                    "--features", root / "features", "--out", run.path, "--params", root / "params.yaml")
        assert r.exit_code == 0, r.output
        n = iterations_of(params, method)
        assert list(run.checkpoints()) == list(range(n + 1))
        summary = run.read_summary()
        assert summary["iterations"] == n and summary["fingerprint"] == run_fingerprint(params, method, seed)
        assert method_spec(method).trainer.section in summary["params"]        # the trainer's own section
    r = _invoke("select", "--method", method, "--runs", trained.runs, "--out", trained.selection,
                "--params", root / "params.yaml")
    assert r.exit_code == 0, r.output
    sel = Selection.read(trained.selection, method)
    by = rule(method, params.train.select_by)
    assert sel.select_by == by == {"bc_risk": "bc_val_loss", "gail_risk": "goal_rate", "airl_risk": "goal_rate"}[method]
    for k, chosen in sel.seeds.items():
        assert chosen.iteration == best_row(trained.run(k).read_history(), by)["iteration"]
        policy, reward, meta = load_policy(sel.checkpoints(trained.runs, [k])[k])
        assert (reward is not None) == method_spec(method).learns_reward == (method == "airl_risk")
    # Evaluated like every learned method; AIRL's g is recorded as the learned reward along the episodes.
    cfg = params.eval.model_copy(update={"max_peds": 4})
    scenes = {"students003": ScenesFolder(root / "scenes").load("students003")}
    episodes, _ = evaluate_method(method, "students003", scenes,
                                  sel.checkpoints(trained.runs, [0]), env=params.env, features=params.features,
                                  baselines=params.baselines, cfg=cfg, drift_segments=[],
                                  record_risk=method_spec(method).learns_reward, progress=False)
    assert len(episodes) == 4
    has_reward = episodes["reward_high_risk"].notna().any() or episodes["reward_low_risk"].notna().any()
    assert has_reward == (method == "airl_risk")


def test_the_fingerprint_of_a_method_reads_its_own_trainer_section():
    base = Params()
    other = Params.model_validate({"bc": {"lr": 0.5}, "gail": {"disc_lr": 0.5}, "airl": {"disc_lr": 0.5}})
    longer = Params.model_validate({"bc": {"epochs": 99}, "irl": {"iterations": 99}})
    for method in ("irl_risk", "rl_risk"):
        assert run_fingerprint(base, method, 0) == run_fingerprint(other, method, 0)   # irl runs keep their runs
    for method in ("bc_risk", "gail_risk", "airl_risk"):
        assert run_fingerprint(base, method, 0) != run_fingerprint(other, method, 0)
        assert run_fingerprint(base, method, 0) == run_fingerprint(
            Params.model_validate({"irl": {"reward_lr": 0.5}}), method, 0)
    assert run_fingerprint(base, "bc_risk", 0) == run_fingerprint(longer, "bc_risk", 0)   # a budget extends a run
    assert iterations_of(longer, "bc_risk") == 99 and iterations_of(longer, "irl_risk") == 99
    assert iterations_of(base, "gail_risk") == base.gail.iterations
