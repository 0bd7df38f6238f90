"""`select`: the checkpoint kept per seed, by the paper's SVF rule or by the training goal rate."""

from __future__ import annotations

import math

import pytest

from pipeline.select import run, select_seed
from socialnav.config import Params
from socialnav.errors import InputError
from socialnav.rl.checkpoint import HISTORY_COLUMNS, checkpoint_path, write_history


def _run_folder(root, svf, goal):
    rows = []
    for k, (d, g) in enumerate(zip(svf, goal)):
        row = dict.fromkeys(HISTORY_COLUMNS, math.nan)
        row.update(iteration=k, svf_diff=d, goal_rate=g)
        rows.append(row)
        path = checkpoint_path(root, k)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"")
    write_history(root / "history.tsv", rows)
    return root


def test_known_answers_for_both_rules(tmp_path):
    # A standing policy at iteration 2 has the smallest SVF difference; iterations 3 and 4 walk.
    run_dir = _run_folder(tmp_path / "r", svf=[1.9, 1.5, 1.36, 1.40, 1.38], goal=[0.0, 0.1, 0.01, 0.47, 0.47])
    assert select_seed(run_dir)["iteration"] == 2
    by_goal = select_seed(run_dir, "goal_rate")
    assert by_goal["iteration"] == 4                      # tie on goal rate: the smaller SVF difference
    assert by_goal["goal_rate"] == 0.47 and by_goal["checkpoint"].endswith("iter_4.pt")


def test_select_stage_records_its_rule_and_best_seed(tmp_path):
    models = tmp_path / "models"
    _run_folder(models / "irl_risk" / "seeds" / "seed_0", svf=[1.5, 1.2], goal=[0.3, 0.1])
    _run_folder(models / "irl_risk" / "seeds" / "seed_1", svf=[1.4, 1.3], goal=[0.2, 0.6])
    p = Params.model_validate({"train": {"seeds": [0, 1], "select_by": "goal_rate"}})
    sel = run(p, "irl_risk", models)
    assert sel["select_by"] == "goal_rate" and sel["best_seed"] == 1
    assert {k: v["iteration"] for k, v in sel["seeds"].items()} == {"0": 0, "1": 1}
    sel = run(Params.model_validate({"train": {"seeds": [0, 1]}}), "irl_risk", models)
    assert sel["select_by"] == "svf_diff" and sel["best_seed"] == 0
    assert {k: v["iteration"] for k, v in sel["seeds"].items()} == {"0": 1, "1": 1}


def test_unknown_rule_is_a_params_error():
    with pytest.raises(ValueError, match="select_by"):
        Params.model_validate({"train": {"select_by": "best"}})
    with pytest.raises(InputError, match="unknown learned method"):
        run(Params(), "nope", "x")
