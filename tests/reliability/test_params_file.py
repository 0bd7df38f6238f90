"""A params file that does not validate is refused by name (issue 13, items 2, 5 and 7).

Through `socialnav validate`, the command dvc.yaml's first stage runs: exit 2 and the bad key on
stderr, before anything is written.
"""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from pipeline.cli import app
from pipeline.validate import OK


def _validate(tmp_path, text: str):
    path = tmp_path / "params.yaml"
    path.write_text(text)
    out = tmp_path / "params.valid"
    result = CliRunner().invoke(app, ["validate", "--params", str(path), "--out", str(out)], env={"NO_COLOR": "1"})
    return result, out


@pytest.mark.parametrize(("text", "expected"), [
    ("train: {seeds: [-1]}", "train.seeds.0: Input should be greater than or equal to 0"),
    ("train: {seeds: [4294967296]}", "train.seeds.0: Input should be less than or equal to 4294967295"),
    ("train: {seeds: [0, 1, 0]}", "duplicate seed(s) in [0, 1, 0]"),
    ("eval: {drift_segments: []}", "eval.drift_segments: List should have at least 1 item"),
    ("eval: {drift_segments: [10, 0]}", "eval.drift_segments.1: Input should be greater than or equal to 1"),
    ("eval: {drift_segments: [-5]}", "eval.drift_segments.0: Input should be greater than or equal to 1"),
    ("irl: {iterations: true}", "irl.iterations: Input should be a valid integer"),
    ("irl: {iterations: '5'}", "irl.iterations: Input should be a valid integer"),
    ("irl: {iterations: 5.0}", "irl.iterations: Input should be a valid integer"),
    ("env: {terminate_on_collision: 1}", "env.terminate_on_collision: Input should be a valid boolean"),
    ("rl: {lr: .inf}", "rl.lr: Input should be a finite number"),
    ("irl: {reward_lr: .nan}", "irl.reward_lr: Input should be a finite number"),
    ("env: {horizon_factor: .inf}", "env.horizon_factor: Input should be a finite number"),
    ("trian: {seeds: [0]}", "trian: unknown key (misspelt?)"),
    ("irl: {iterations: 3}\nirl: {iterations: 4}\n", "key 'irl' given twice (lines 1 and 2)"),
    ("rl: {lr: 0.1, lr: 0.2}", "key 'lr' given twice"),
    ("", "empty params file"),
    ("train: {scenes: [uni_examples]}\nfeatures: {scenes: [students003]}",
     "train.scenes: ['uni_examples'] must also be in features.scenes"),
    ("features: {sets: [risk]}", "read feature set(s) ['risk_ext', 'risk_ttc', 'sam_gc', 'vasquez_f1_gc', "
                                 "'vasquez_f3_gc'] that features.sets (['risk']) does not compute"),
])
def test_a_bad_params_file_is_refused_naming_the_key(tmp_path, text, expected):
    result, out = _validate(tmp_path, text)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert result.stderr.startswith("error: ") and expected in result.stderr, result.stderr
    assert not out.exists()


def test_a_valid_file_writes_the_same_marker_whatever_it_holds(tmp_path):
    result, out = _validate(tmp_path, "irl: {iterations: 3}")
    assert result.exit_code == 0, result.output
    first = out.read_bytes()
    result, out = _validate(tmp_path, "{}")            # `{}`: every default, said on purpose
    assert result.exit_code == 0 and out.read_bytes() == first == OK.encode()
    result, _ = _validate(tmp_path, "features: {sets: [risk]}\ntrain: {methods: [irl_risk, rl_risk]}\n"
                              "benchmark: {methods: [irl_risk, rl_risk, bc_risk, gail_risk]}")
    assert result.exit_code == 0, result.output       # rl_risk reads the risk set too
