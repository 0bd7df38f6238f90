"""The method_params stage: each learned method's train stages depend on a file of exactly the values its runs read
(the run fingerprint's inputs and the budget), so another trainer's params rerun nothing of it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from pipeline import method_params
from pipeline import train as train_stage
from socialnav.config import Params, run_fingerprint
from socialnav.config.identity import FEATURES_NOT_READ, first_difference, method_inputs, trainer_section
from socialnav.errors import InputError
from socialnav.methods import LEARNED

ROOT = Path(__file__).resolve().parents[2]
METHODS = ["irl_risk", "rl_risk", "bc_risk", "gail_risk", "airl_risk"]


def _files(params: Params, out: Path) -> dict[str, bytes]:
    method_params.run(params, out)
    return {p.stem: p.read_bytes() for p in sorted(out.iterdir())}


def _with(section: str, key: str, value: object) -> Params:
    return Params.model_validate({"train": {"methods": METHODS}, section: {key: value}})


@pytest.mark.parametrize("section, key, value, moved", [
    ("gail", "disc_lr", 0.02, {"gail_risk"}),
    ("airl", "entropy_weight", 0.2, {"airl_risk"}),
    ("bc", "epochs", 7, {"bc_risk"}),                                  # a budget: the file holds it too
    ("irl", "iterations", 7, {"irl_risk", "rl_risk"}),                 # MEDIRL and the RL baseline share irl.*
    ("irl", "reward_lr", 0.01, {"irl_risk", "rl_risk"}),
    ("rl", "gamma", 0.9, set(METHODS)),                                # every trainer's policy solver
    ("env", "control_every", 5, set(METHODS)),
    ("features", "sets", ["risk"], set()),                              # what is computed, not what a run reads
    ("train", "seeds", [0, 7], set()),                                  # a seed is its own stage
])
def test_a_param_moves_the_files_of_the_methods_that_read_it(tmp_path, section, key, value, moved):
    base = _files(Params.model_validate({"train": {"methods": METHODS}}), tmp_path / "a")
    params = _with(section, key, value)
    if section == "train":
        params = Params.model_validate({"train": {"methods": METHODS, key: value}})
    other = _files(params, tmp_path / "b")
    assert set(base) == set(other) == set(METHODS)
    assert {m for m in METHODS if base[m] != other[m]} == moved


def test_a_file_moves_exactly_when_the_run_fingerprint_or_the_budget_does(tmp_path):
    # The file stands for the fingerprint's inputs: every change of one is a change of the other.
    base = Params.model_validate({"train": {"methods": METHODS}})
    for section, key, value in [("gail", "disc_lr", 0.02), ("irl", "reward_lr", 0.01), ("rl", "gamma", 0.9),
                                ("features", "scenes", ["students003"]), ("train", "num_threads", 2)]:
        other = Params.model_validate({"train": {"methods": METHODS, **({key: value} if section == "train" else {})},
                                       **({section: {key: value}} if section != "train" else {})})
        for m in METHODS:
            same_file = method_params.record_text(base, m) == method_params.record_text(other, m)
            assert same_file == (run_fingerprint(base, m, 0) == run_fingerprint(other, m, 0)), (section, key, m)


def test_the_record_is_the_sections_its_trainer_reads():
    params = Params.model_validate({})
    for method in LEARNED:
        section, budget = trainer_section(method)
        inputs = method_inputs(params, method)
        assert set(inputs) == {"env", "features", "rl", "train", section}
        assert budget not in inputs[section] and not FEATURES_NOT_READ & set(inputs["features"])


def test_dvc_yaml_train_stages_depend_on_their_methods_file_and_method_params_lists_every_section():
    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    train = stages["train"]
    assert "params" not in train and "data/method_params/${item.method}.json" in train["deps"]
    assert "--method-params 'data/method_params/{method}.json'" in train["cmd"]
    listed = {str(p) for p in stages["method_params"]["params"]}
    assert stages["method_params"]["outs"] == ["data/method_params"]
    params = Params.model_validate({})
    for method in LEARNED:   # every value of every method's record is under a listed key
        record = method_inputs(params, method)
        for section, values in record.items():
            for key in values:
                assert section in listed or f"{section}.{key}" in listed, (method, section, key)
    assert "train.methods" in listed


def test_first_difference_names_the_dotted_key():
    assert first_difference({"a": {"b": 1, "c": 2}}, {"a": {"b": 1, "c": 3}}) == "a.c"
    assert first_difference({"a": 1}, {"a": 1, "z": 0}) == "z"
    assert first_difference({"a": [1, 2]}, {"a": [1, 2]}) is None
    assert first_difference({"a": 1}, {"a": 1.0}) == "a"                # JSON 1 and 1.0 are other values
    assert first_difference(1, 2) == ""


def test_train_refuses_a_stale_file_before_any_work(tmp_path):
    params = Params.model_validate({"train": {"methods": ["irl_risk"]}})
    method_params.run(params, tmp_path / "mp")
    path = tmp_path / "mp" / "irl_risk.json"
    train_stage.check_method_params(params, "irl_risk", path)   # its own values: fine
    changed = Params.model_validate({"train": {"methods": ["irl_risk"]}, "irl": {"reward_lr": 0.5}})
    out = tmp_path / "run"
    with pytest.raises(InputError, match=r"irl_risk\.json: not this params file's values for irl_risk .*"
                                         r"inputs\.irl\.reward_lr.*dvc repro method_params"):
        train_stage.run(changed, "irl_risk", 0, tmp_path / "scenes", tmp_path / "features", out,
                        method_params=path)
    assert not out.exists()
    with pytest.raises(InputError, match="gail_risk"):            # another method's file
        train_stage.check_method_params(params, "gail_risk", path)
    path.write_text("{not json")
    with pytest.raises(InputError, match="not valid JSON"):
        train_stage.check_method_params(params, "irl_risk", path)


def test_the_file_is_sorted_json_of_the_record(tmp_path):
    params = Params.model_validate({"train": {"methods": ["irl_risk", "bc_risk"]}})
    files = _files(params, tmp_path / "mp")
    assert set(files) == {"irl_risk", "bc_risk"}
    rec = json.loads(files["bc_risk"])
    assert rec["method"] == "bc_risk" and rec["budget"] == {"bc.epochs": params.bc.epochs}
    assert rec["inputs"]["bc"] == params.bc.model_dump(mode="json", exclude={"epochs"})
