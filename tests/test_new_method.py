"""A learned method is defined in one place (issue 28): a throwaway method with its own trainer, added to a
temporary registry, goes through `socialnav train`, `socialnav select` and an evaluation, and no module of the
project names it.

The trainer learns nothing on purpose (each iteration only measures its untrained policy): what is checked is that
the registry entry alone (``socialnav.methods.MethodSpec``: its feature set, its ``TrainerSpec`` with a lazy
factory, params section and budget key, its selection rule, colour and report group) is all the stages read.
"""

from __future__ import annotations

import math

import pytest
import yaml
from typer.testing import CliRunner

from pipeline.cli import app
from socialnav import methods
from socialnav.artifacts import MethodModels, ScenesFolder, Selection
from socialnav.config import Params, iterations_of, run_fingerprint
from socialnav.eval.evaluate import evaluate_method
from socialnav.methods import SELECTION_RULES, MethodSpec, TrainerSpec, method_colour, method_order
from socialnav.training import TrainerBase, outcome_row
from tests.support import write_stage_inputs

NAME = "still_risk"
SPEC = MethodSpec(NAME, True, feature_set="risk",
                  trainer=TrainerSpec("still", "tests.test_new_method:Still", "bc", "epochs", False),
                  colour=(1, 2, 3, 255), group="imitation", select_by=SELECTION_RULES["goal_rate"])


class Still(TrainerBase):
    """A trainer of the ``socialnav.training.Trainer`` protocol that never updates its policy."""

    def __init__(self, scene, expert, params, features, section, rl, *, rng, generator, device="cpu"):
        super().__init__(scene, expert, params, features, rl, rng=rng, generator=generator, device=device)
        self.section = section

    def run_iteration(self) -> dict:
        k = self.iteration + 1
        row = outcome_row(k, self.greedy_rollout(), self.expert, None, (math.nan,) * 3)
        self.iteration = k
        return row

    def own_state(self) -> dict:
        return {}

    def load_own_state(self, sd: dict) -> None:
        pass


@pytest.fixture
def registry(monkeypatch):
    monkeypatch.setitem(methods.LEARNED, NAME, SPEC)
    return SPEC


def _invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.mark.slow
def test_a_method_added_to_the_registry_alone_trains_selects_and_evaluates(registry, tmp_path, mirror):
    from socialnav.data.vsp import load_vsp_scene

    params = Params.model_validate({"train": {"max_peds": 6, "seeds": [0, 1], "methods": ["irl_risk", NAME]},
                                    "bc": {"epochs": 2}, "rl": {"hidden": 16}})
    write_stage_inputs(tmp_path, load_vsp_scene(mirror / "students003.vsp", "students003", params.data).scene,
                       params, 6)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params.model_dump(mode="json", by_alias=True)))
    models = MethodModels(tmp_path / "models", NAME)
    for seed in (0, 1):
        r = _invoke("train", "--method", NAME, "--seed", seed, "--scenes", tmp_path / "scenes", "--features",
                    tmp_path / "features", "--out", models.run(seed).path, "--params", tmp_path / "params.yaml")
        assert r.exit_code == 0, r.output
        assert list(models.run(seed).checkpoints()) == [0, 1, 2] == list(range(iterations_of(params, NAME) + 1))
        summary = models.run(seed).read_summary()
        assert summary["fingerprint"] == run_fingerprint(params, NAME, seed) and "bc" in summary["params"]
    r = _invoke("select", "--method", NAME, "--runs", models.runs, "--out", models.selection,
                "--params", tmp_path / "params.yaml")
    assert r.exit_code == 0, r.output
    selection = Selection.read(models.selection, NAME)
    assert selection.select_by == "goal_rate" and sorted(selection.seeds) == [0, 1]
    scenes = {"students003": ScenesFolder(tmp_path / "scenes").load("students003")}
    episodes, _ = evaluate_method(NAME, "students003", scenes, selection.checkpoints(models.runs, [0, 1]),
                                  env=params.env, features=params.features, baselines=params.baselines,
                                  cfg=params.eval.model_copy(update={"max_peds": 3}), drift_segments=[],
                                  record_risk=False, progress=False)
    assert len(episodes) == 6 and set(episodes["method"]) == {NAME} and sorted(set(episodes["seed"])) == [0, 1]
    # Shown as the registry says: its own colour, after the learned methods registered before it.
    assert method_colour(NAME) == (1, 2, 3, 255)
    assert method_order(NAME) > method_order("airl_risk") and method_order(NAME) < method_order("potential_field")


def test_without_its_registry_entry_the_name_is_unknown():
    with pytest.raises(ValueError, match="unknown learned method 'still_risk'"):
        Params.model_validate({"train": {"methods": [NAME]}})
