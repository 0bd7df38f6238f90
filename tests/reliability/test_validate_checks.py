"""Validate refuses what the stages would refuse, and every message names the right thing (issue 52, items 3-5).

- folds: a scene not registered, a training scene without features, a scene tested by two folds, a fold name
  with a '-' (and the rule it is shown says so);
- bounds: learning rates <= 10, loss weights <= 1e4, every other float within ±1e6, each named by its key, so
  no value reaches torch as a number it cannot hold;
- SOCIALNAV_FLOAT_PATH;
- a checkpoint of a newer format, an output path under an existing file.
"""

from __future__ import annotations

import pytest
import torch
import yaml
from typer.testing import CliRunner

from pipeline.cli import app
from socialnav.config import Params
from socialnav.errors import InputError
from socialnav.io import describe_write_failure
from socialnav.rl.checkpoint import FORMAT, NewerCheckpointError, load_checkpoint, save_checkpoint


def _validate(tmp_path, raw: dict, env: dict | None = None):
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    out = tmp_path / "params.valid"
    result = CliRunner().invoke(app, ["validate", "--params", str(path), "--out", str(out)],
                                env={"NO_COLOR": "1", **(env or {})})
    return result, out


def _refused(tmp_path, raw: dict, *expected: str, env: dict | None = None) -> str:
    result, out = _validate(tmp_path, raw, env)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output and result.stderr.startswith("error: "), result.stderr
    for e in expected:
        assert e in result.stderr, (e, result.stderr)
    assert not out.exists()
    return result.stderr


FOLD = {"test": ["students001"], "train": ["students003"]}


def test_a_fold_scene_not_registered_is_refused_by_validate(tmp_path):
    _refused(tmp_path, {"benchmark": {"folds": {"a": {"test": ["nowhere"], "train": ["students003"]}}}},
             "benchmark.folds.a.test: scene(s) ['nowhere'] not registered in data.scenes")
    _refused(tmp_path, {"benchmark": {"folds": {"a": {"test": ["students001"], "train": ["nowhere"]}}}},
             "benchmark.folds.a.train: scene(s) ['nowhere'] not registered")


def test_a_fold_training_scene_without_features_is_refused_by_validate(tmp_path):
    raw = {"features": {"scenes": ["students003"]}, "benchmark": {"folds": {"a": {"test": ["students003"],
                                                                                   "train": ["students001"]}}}}
    _refused(tmp_path, raw, "benchmark.folds.a.train: ['students001'] must also be in features.scenes")


def test_the_default_folds_are_checked_too(tmp_path):
    # dvc.yaml holds the benchmark's stages beside the main run's, so a registry trimmed for the main run alone
    # would fail `dvc repro` at the first fold stage: validate says so first, naming the key.
    _refused(tmp_path, {"features": {"scenes": ["students003"]}}, "benchmark.folds.eth.train:",
             "beside the main run's")


def test_a_scene_tested_by_two_folds_is_refused(tmp_path):
    raw = {"benchmark": {"folds": {"a": FOLD, "b": {"test": ["students001"], "train": ["crowds_zara01"]}}}}
    _refused(tmp_path, raw, "scene 'students001' is tested by both fold 'a' and fold 'b'")


def test_the_fold_name_rule_says_no_dash(tmp_path):
    err = _refused(tmp_path, {"benchmark": {"folds": {"a-b": FOLD}}}, "fold name 'a-b'")
    assert "no '-'" in err and "'-', starting" not in err


def test_good_folds_still_validate(tmp_path):
    result, out = _validate(tmp_path, {"benchmark": {"folds": {"a": FOLD, "b.2": {"test": ["crowds_zara01"],
                                                                                 "train": ["students003"]}}}})
    assert result.exit_code == 0, result.output
    assert out.exists()


@pytest.mark.parametrize(("section", "key", "bound"), [
    ("bc", "lr", "less than or equal to 10"), ("rl", "lr", "less than or equal to 10"),
    ("irl", "reward_lr", "less than or equal to 10"), ("gail", "disc_lr", "less than or equal to 10"),
    ("airl", "disc_lr", "less than or equal to 10"), ("gail", "disc_l2", "less than or equal to 10000"),
    ("irl", "reward_l2", "less than or equal to 10000"), ("airl", "entropy_weight", "less than or equal to 10000"),
    ("rl", "entropy_coef", "less than or equal to 10000"), ("rl", "value_coef", "less than or equal to 10000"),
    ("rl", "goal_reward", "within ±1e+06"), ("rl", "max_grad_norm", "within ±1e+06"),
    ("baselines", "potential_field", "within ±1e+06"), ("features", "tau", "within ±1e+06"),
])
def test_a_huge_value_is_refused_naming_its_key(tmp_path, section, key, bound):
    value = {"k_att": 1e300} if key == "potential_field" else 1e300
    err = _refused(tmp_path, {section: {key: value}}, bound)
    assert f"{section}.{key}" in err, err


def test_every_default_is_inside_the_bounds():
    Params()                       # the defaults validate (a bound below a default would fail here)


def test_a_bad_float_path_is_refused_by_validate(tmp_path):
    _refused(tmp_path, {}, "SOCIALNAV_FLOAT_PATH='fast': expected one of ['portable', 'native']",
             env={"SOCIALNAV_FLOAT_PATH": "fast"})


def test_a_checkpoint_of_a_newer_format_says_upgrade(tmp_path):
    path = tmp_path / "run" / "checkpoints" / "iter_0.pt"
    path.parent.mkdir(parents=True)
    save_checkpoint(path, {"format": FORMAT + 97, "policy": {"w": torch.zeros(1)}})
    with pytest.raises(NewerCheckpointError, match="written by a newer socialnav .checkpoint format 99; this one "
                                                   f"reads format {FORMAT}.: upgrade socialnav, or retrain"):
        load_checkpoint(path)
    save_checkpoint(path, {"format": FORMAT - 1, "policy": {"w": torch.zeros(1)}})
    with pytest.raises(InputError, match="rerun `socialnav train`") as e:    # older: retraining is the remedy
        load_checkpoint(path)
    assert not isinstance(e.value, NewerCheckpointError)


def test_an_output_under_an_existing_file_says_so(tmp_path):
    (tmp_path / "afile").write_text("x")
    try:
        (tmp_path / "afile" / "x").mkdir(parents=True)
    except OSError as e:
        message = describe_write_failure(e, fallback=tmp_path / "afile" / "x" / "out.json")
    assert message == (f"{tmp_path}/afile/x/out.json: cannot be written: {tmp_path}/afile is a file, and the path "
                       "needs a folder there")
    (tmp_path / "p.yaml").write_text("{}\n")
    result = CliRunner().invoke(app, ["validate", "--params", str(tmp_path / "p.yaml"), "--out",
                                      str(tmp_path / "afile" / "sub" / "params.valid")], env={"NO_COLOR": "1"})
    assert result.exit_code == 2 and "afile is a file, and the path needs a folder there" in result.stderr, \
        result.stderr
