"""The method registry is the one definition of a method: its trainer, section, budget, reward, rule and colour."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from socialnav.config import Params, iterations_of, trainer_section
from socialnav.methods import (
    BASELINES,
    GROUPS,
    KNOWN,
    LEARNED,
    SELECTION_RULES,
    learned_spec,
    method_colour,
    method_spec,
)


def test_every_registry_method_has_its_own_colour_and_a_scheduled_one_a_darker_shade():
    colours = {m: method_spec(m).colour for m in KNOWN}
    assert len(set(colours.values())) == len(KNOWN), colours
    assert all(len(c) == 4 and all(0 <= v <= 255 for v in c) and c[3] == 255 for c in colours.values())
    assert method_colour("not_a_method") not in colours.values()
    r, g, b, _ = method_spec("orca").colour
    assert method_colour("orca_k10") == (int(0.6 * r), int(0.6 * g), int(0.6 * b), 255)


def test_the_viewer_colours_are_the_registry_colours_without_a_display():
    from socialnav.viz.layout import METHOD_COLOURS
    from socialnav.viz.layout import method_colour as viewer_colour

    assert set(METHOD_COLOURS) == set(KNOWN)
    # Issue 28: orca, straight_to_goal, keep_course and ground_truth used to share the fallback grey.
    for m in ("orca", "straight_to_goal", "keep_course", "ground_truth", "potential_field_k10"):
        assert viewer_colour(m) == method_colour(m) != (250, 250, 250, 255), m


def test_each_learned_method_names_its_trainer_section_budget_and_reward():
    want = {"irl_risk": ("medirl", "irl", "iterations", True), "rl_risk": ("rl", "irl", "iterations", False),
            "bc_risk": ("bc", "bc", "epochs", False), "gail_risk": ("gail", "gail", "iterations", False),
            "airl_risk": ("airl", "airl", "iterations", True)}
    for m, (name, section, budget, reward) in want.items():
        t = learned_spec(m).trainer
        assert (t.name, t.section, t.budget, t.learns_reward) == (name, section, budget, reward), m
        assert method_spec(m).learns_reward is reward
        assert trainer_section(m) == (section, budget)
    params = Params.model_validate({"irl": {"iterations": 7}, "bc": {"epochs": 4}, "gail": {"iterations": 3},
                                    "airl": {"iterations": 2}})
    assert [iterations_of(params, m) for m in ("irl_sam_gc", "rl_risk", "bc_risk_ext", "gail_risk", "airl_risk")] \
        == [7, 7, 4, 3, 2]
    assert all(not s.learned and s.trainer is None and not s.learns_reward for s in BASELINES.values())
    with pytest.raises(ValueError, match="baseline"):
        learned_spec("orca")


def test_every_trainer_factory_resolves_to_a_class_with_the_trainer_protocol():
    from socialnav.training import Trainer

    members = [m for m in dir(Trainer) if not m.startswith("_")] + list(Trainer.__annotations__)
    for spec in LEARNED.values():
        cls = spec.trainer.load()
        missing = [m for m in members if not hasattr(cls, m) and m not in ("features", "expert", "policy",
                                                                           "reward_net", "iteration")]
        assert not missing, (spec.name, missing)
        assert spec.group in GROUPS and spec.feature_set


def test_the_registry_imports_no_torch():
    res = subprocess.run([sys.executable, "-c", "import socialnav.methods, sys; assert 'torch' not in sys.modules"],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr


ROWS = [  # iteration, svf_diff, goal_rate, bc_val_loss: worked out by hand below
    {"iteration": 0, "svf_diff": math.nan, "goal_rate": 1.0, "bc_val_loss": 0.1},
    {"iteration": 1, "svf_diff": 0.5, "goal_rate": 0.6, "bc_val_loss": 0.9},
    {"iteration": 2, "svf_diff": 0.2, "goal_rate": 0.4, "bc_val_loss": math.nan},
    {"iteration": 3, "svf_diff": 0.3, "goal_rate": 0.6, "bc_val_loss": 0.7},
    {"iteration": 4, "svf_diff": 0.2, "goal_rate": 0.1, "bc_val_loss": 0.7},
]


def test_the_selection_rules_are_callables_with_known_answers():
    # Row 0 has no SVF difference: never chosen. svf_diff: 0.2 at 2 and 4, the earlier wins. goal_rate: 0.6 at 1
    # and 3, the smaller SVF difference (3) wins. bc_val_loss: 0.7 at 3 and 4 (2 is NaN), the earlier wins.
    assert [SELECTION_RULES[r](ROWS)["iteration"] for r in ("svf_diff", "goal_rate", "bc_val_loss")] == [2, 3, 3]
    assert method_spec("bc_risk").select_by is SELECTION_RULES["bc_val_loss"]
    assert method_spec("irl_risk").rule("goal_rate") is SELECTION_RULES["goal_rate"]
    assert method_spec("gail_risk").rule("svf_diff") is SELECTION_RULES["goal_rate"]
    # The hand-made reward drives no SVF difference down: rl_risk keeps its best training goal rate.
    assert method_spec("rl_risk").rule("svf_diff") is SELECTION_RULES["goal_rate"]
    assert method_spec("irl_risk").rule("svf_diff") is SELECTION_RULES["svf_diff"]
    assert method_spec("irl_risk_ttc_nc").rule("svf_diff") is SELECTION_RULES["goal_rate"]
    with pytest.raises(ValueError, match="no column bc_val_loss"):
        SELECTION_RULES["bc_val_loss"]([{k: v for k, v in r.items() if k != "bc_val_loss"} for r in ROWS])


def test_dvc_yaml_method_params_stage_reads_every_trainer_section_of_the_registry():
    # The method_params stage writes each method's values for its train stages (DVC's matrix cannot give one
    # method its own params), so its params are the union of the registry's trainer sections: a new trainer's
    # section must be listed there (tests/pipeline/test_method_params.py checks each value is covered).
    from pathlib import Path

    import yaml

    from socialnav.methods import TRAINERS

    stages = yaml.safe_load((Path(__file__).resolve().parents[1] / "dvc.yaml").read_text())["stages"]
    for stage in ("method_params", "report"):
        params = {p for p in stages[stage]["params"] if isinstance(p, str)}
        missing = {t.section for t in TRAINERS.values()} - params
        assert not missing, (stage, missing)


def test_a_method_names_its_own_demonstrations_or_follows_train_demonstrations():
    from socialnav.methods import MethodSpec

    assert method_spec("irl_risk_ttc_nc").trains_on("all") == "no_contact"
    assert method_spec("irl_risk_ttc_nc").feature_set == method_spec("irl_risk_ttc").feature_set == "risk_ttc"
    assert method_spec("irl_risk").trains_on("all") == "all"
    assert method_spec("irl_risk").trains_on("no_contact") == "no_contact"
    with pytest.raises(ValueError, match="demonstrations 'some'; expected one of .'all', 'no_contact'."):
        MethodSpec("x", True, feature_set="risk", demonstrations="some")
    with pytest.raises(ValueError, match="on a learned method"):
        MethodSpec("x", False, controller="orca", demonstrations="no_contact")
