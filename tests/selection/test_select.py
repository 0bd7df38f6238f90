"""`select`: the iteration kept per seed, by the paper's SVF rule or by the training goal rate."""

from __future__ import annotations

import math

import pytest

from pipeline.select import run
from socialnav.artifacts import RunFolder, Selection
from socialnav.config import Params
from socialnav.errors import InputError
from socialnav.selection.rules import choose
from tests.support import write_trained_run


def _run_folder(root, svf, goal):
    """A finished irl_risk run of seed ``root``'s ``seed_<k>`` (seed 0 otherwise) with these history values."""
    seed = int(root.name.removeprefix("seed_")) if root.name.startswith("seed_") else 0
    write_trained_run(root.parent, "irl_risk", seed, svf, goal_rate=goal)
    run = RunFolder(root.parent / f"seed_{seed}")
    if run.path != root:
        run.path.rename(root)
    return RunFolder(root)


def test_known_answers_for_both_rules(tmp_path):
    # A standing policy at iteration 2 has the smallest SVF difference; iterations 3 and 4 walk.
    run = _run_folder(tmp_path / "r", svf=[1.9, 1.5, 1.36, 1.40, 1.38], goal=[0.0, 0.1, 0.01, 0.47, 0.47])
    assert choose(run, "svf_diff", "irl_risk", 0).iteration == 2
    by_goal = choose(run, "goal_rate", "irl_risk", 0)
    assert by_goal.iteration == 4                      # tie on goal rate: the smaller SVF difference
    assert by_goal.goal_rate == 0.47 and by_goal.svf_diff == 1.38


def test_nan_rows_are_skipped_and_an_all_nan_history_is_an_input_error(tmp_path):
    run = _run_folder(tmp_path / "r", svf=[math.nan, 1.2, 1.1], goal=[0.9, 0.1, 0.0])
    assert choose(run, "goal_rate").iteration == 1     # the NaN row's 0.9 does not count (method, seed: run.json)
    empty = _run_folder(tmp_path / "e", svf=[math.nan], goal=[0.5])
    with pytest.raises(InputError, match=r"/e: no iteration with an SVF difference"):
        choose(empty, "svf_diff")


def test_a_missing_checkpoint_is_an_incomplete_run(tmp_path):
    run = _run_folder(tmp_path / "r", svf=[1.5, 1.2], goal=[0.3, 0.1])
    run.checkpoint(1).unlink()
    with pytest.raises(InputError, match=r"checkpoints of iterations \[0\] \(1\), but run.json says iterations 0..1"):
        choose(run, "svf_diff")


def test_select_stage_writes_iterations_not_paths(tmp_path):
    runs = tmp_path / "models" / "irl_risk" / "seeds"
    _run_folder(runs / "seed_0", svf=[1.5, 1.2], goal=[0.3, 0.1])
    _run_folder(runs / "seed_1", svf=[1.4, 1.3], goal=[0.2, 0.6])
    out = tmp_path / "selected.json"
    sel = run(Params.model_validate({"train": {"seeds": [0, 1], "select_by": "goal_rate"}}), "irl_risk", runs, out)
    assert sel.select_by == "goal_rate" and sel.best_seed == 1
    assert {k: c.iteration for k, c in sel.seeds.items()} == {0: 0, 1: 1}
    assert Selection.read(out, "irl_risk") == sel
    assert "iter_" not in out.read_text() and str(tmp_path) not in out.read_text()     # iterations, not paths
    sel = run(Params.model_validate({"train": {"seeds": [0, 1]}}), "irl_risk", runs, out)
    assert sel.select_by == "svf_diff" and sel.best_seed == 0
    assert {k: c.iteration for k, c in sel.seeds.items()} == {0: 1, 1: 1}
    # The checkpoints are found from the run folders the selection is given, wherever they are.
    moved = tmp_path / "elsewhere"
    runs.rename(moved)
    assert sel.checkpoints(moved, [0, 1]) == {0: moved / "seed_0" / "checkpoints" / "iter_1.pt",
                                             1: moved / "seed_1" / "checkpoints" / "iter_1.pt"}


def test_missing_run_folders_and_bad_names_fail_before_writing(tmp_path):
    out = tmp_path / "selected.json"
    with pytest.raises(InputError, match=r"missing training run folder\(s\) for irl_risk: .*seed_2"):
        run(Params.model_validate({"train": {"seeds": [2]}}), "irl_risk", tmp_path / "runs", out)
    with pytest.raises(InputError, match="unknown learned method"):
        run(Params(), "nope", tmp_path, out)
    with pytest.raises(ValueError, match="select_by"):
        Params.model_validate({"train": {"select_by": "best"}})
    assert not out.exists()


def _bc_run_folder(root, val_loss, goal):
    """A finished bc_risk run of seed ``root``'s ``seed_<k>`` with these held-out losses and goal rates."""
    seed = int(root.name.removeprefix("seed_"))
    return write_trained_run(root.parent, "bc_risk", seed, [1.5] * len(goal), goal_rate=goal,
                             columns={"bc_val_loss": val_loss})


def test_each_method_selects_by_its_own_rule(tmp_path):
    from socialnav.selection.rules import rule

    assert rule("irl_risk", "svf_diff") == "svf_diff" and rule("irl_risk", "goal_rate") == "goal_rate"
    assert rule("rl_risk", "goal_rate") == "goal_rate"
    assert rule("bc_risk", "svf_diff") == rule("bc_risk_ext", "goal_rate") == "bc_val_loss"
    assert rule("gail_risk", "svf_diff") == rule("airl_risk", "svf_diff") == "goal_rate"
    # bc: the lowest held-out loss, not the goal rate; the history column written by the trainer is read back.
    runs = tmp_path / "models" / "bc_risk" / "seeds"
    _bc_run_folder(runs / "seed_0", val_loss=[3.5, 1.4, 1.3, 1.35], goal=[0.0, 0.2, 0.06, 0.5])
    _bc_run_folder(runs / "seed_1", val_loss=[3.5, 1.2, 1.25], goal=[0.0, 0.1, 0.3])
    assert choose(RunFolder(runs / "seed_0"), "bc_val_loss", "bc_risk", 0).iteration == 2
    sel = run(Params.model_validate({"train": {"seeds": [0, 1]}}), "bc_risk", runs, tmp_path / "s.json")
    assert sel.select_by == "bc_val_loss" and {k: c.iteration for k, c in sel.seeds.items()} == {0: 2, 1: 1}
    assert sel.best_seed == 1                  # held-out losses of different splits do not compare: by goal rate
    assert Selection.read(tmp_path / "s.json", "bc_risk") == sel
    # An irl history has no held-out loss: the rule names the column it needs.
    irl = _run_folder(tmp_path / "irl", svf=[1.5, 1.2], goal=[0.3, 0.1])
    with pytest.raises(InputError, match="no column bc_val_loss"):
        choose(irl, "bc_val_loss", "irl_risk", 0)
