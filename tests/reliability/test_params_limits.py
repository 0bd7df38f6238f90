"""No params value can run a command or size memory and time without bound (issue 23, items 1 and 4).

Through `socialnav validate` (dvc.yaml's first stage, and what `socialnav repro` reads before DVC):

- every name that reaches a dvc.yaml command or a path (a scene, an evaluation dataset, a method, a
  feature set) matches one pattern; shell metacharacters, ``..``, slashes and spaces are refused by key;
- every value that sizes memory or time has a bound;
- YAML: aliases are bounded before they are expanded (an alias bomb fails at once with a short
  message), merge keys (``<<:``) work, nothing in any YAML file ends in a traceback, and an error
  never echoes more than a few hundred characters of the input.
"""

from __future__ import annotations

import time

import pytest
import yaml
from typer.testing import CliRunner

from pipeline.cli import app
from socialnav.config import load_params

HOSTILE = ["x; touch /tmp/PWNED; #", "../../../escape", "a/b", "a b", "..", "a..b", "$(id)", "`id`", "-rf",
           ".hidden", "", "x\ny", "na\u00efve", "a" * 65, "x|y", "x>y", "x&y", "*", "~"]


def _validate(tmp_path, text: str):
    path = tmp_path / "params.yaml"
    path.write_text(text)
    out = tmp_path / "params.valid"
    t0 = time.perf_counter()
    result = CliRunner().invoke(app, ["validate", "--params", str(path), "--out", str(out)], env={"NO_COLOR": "1"})
    return result, out, time.perf_counter() - t0


def _refused(tmp_path, text: str, *expected: str) -> str:
    result, out, seconds = _validate(tmp_path, text)
    assert result.exit_code == 2, (text[:200], result.output[:2000])
    assert "Traceback" not in result.output                          # exit 2: not an exception (that is 1)
    assert result.stderr.startswith("error: "), result.stderr[:2000]
    for e in expected:
        assert e in result.stderr, (e, result.stderr[:2000])
    assert len(result.stderr) < 4000, len(result.stderr)              # never the input echoed in full
    assert max(len(line) for line in result.stderr.splitlines()) <= 400
    assert not out.exists() and seconds < 20
    return result.stderr


def _dump(raw: dict) -> str:
    return yaml.safe_dump(raw, allow_unicode=True)


# ----------------------------------------------------------------------------- item 1: names
@pytest.mark.parametrize("name", HOSTILE)
def test_a_hostile_dataset_name_is_refused(tmp_path, name):
    err = _refused(tmp_path, _dump({"eval": {"datasets": {name: ["students003"]}}}), "eval.datasets")
    assert "letters, digits" in err


@pytest.mark.parametrize("name", HOSTILE)
def test_a_hostile_scene_name_is_refused(tmp_path, name):
    raw = {"data": {"scenes": {name: {"format": "vsp", "file": "students003.vsp"}}}}
    assert "letters, digits" in _refused(tmp_path, _dump(raw), "data.scenes")


@pytest.mark.parametrize("key", ["features.sets", "train.methods", "eval.baselines", "record.methods",
                                 "features.scenes", "train.scenes"])
@pytest.mark.parametrize("name", ["x; touch /tmp/PWNED; #", "../escape", "a b", "a/b"])
def test_a_hostile_method_feature_set_or_scene_list_entry_is_refused(tmp_path, key, name):
    section, field = key.split(".")
    _refused(tmp_path, _dump({section: {field: [name]}}), key)


@pytest.mark.parametrize("name", ["x; touch /tmp/PWNED; #", "../escape"])
def test_a_hostile_scene_of_a_dataset_is_refused(tmp_path, name):
    _refused(tmp_path, _dump({"eval": {"datasets": {"ok": [name]}}}), "eval.datasets")


def test_good_names_still_validate(tmp_path):
    raw = {"data": {"scenes": {"my-scene.v2": {"format": "social_gan", "file": "students003.txt"},
                               "other_1": {"format": "social_gan", "file": "students001.txt"}}},
           "features": {"scenes": ["my-scene.v2"]}, "train": {"scenes": ["my-scene.v2"]},
           "eval": {"datasets": {"Zara_all.2": ["my-scene.v2"]}},
           # validate checks every benchmark fold too: the default folds name scenes this registry lacks
           "benchmark": {"folds": {"f.1": {"test": ["other_1"], "train": ["my-scene.v2"]}}}}
    result, out, _ = _validate(tmp_path, _dump(raw))
    assert result.exit_code == 0, result.output
    assert out.exists()


# ----------------------------------------------------------------------------- item 4: bounds
@pytest.mark.parametrize(("text", "key"), [
    ("train: {seeds: [" + ", ".join(map(str, range(10_000))) + "]}", "train.seeds"),
    ("eval: {bootstrap: 1000000000}", "eval.bootstrap"),
    ("rl: {hidden: 10000000}", "rl.hidden"),
    ("irl: {reward_hidden: 10000000}", "irl.reward_hidden"),
    ("features: {count_cap: 1000000000000000000000000000000}", "features.count_cap"),
    ("features: {count_cap: 256}", "features.count_cap"),               # the counts are uint8
    ("eval: {drift_segments: [100000000]}", "eval.drift_segments.0"),
    ("eval: {drift_segments: [" + ", ".join(map(str, range(1, 5000))) + "]}", "eval.drift_segments"),
    ("data: {fps: 1.0e-3}", "data.fps"),
    ("data: {fps: 1.0e+300}", "data.fps"),
    ("env: {control_every: 100000}", "env.control_every"),
    ("env: {horizon_factor: 1.0e+9}", "env.horizon_factor"),
    ("irl: {iterations: 100000000}", "irl.iterations"),
    ("irl: {rl_updates_per_iter: 100000000}", "irl.rl_updates_per_iter"),
    ("rl: {n_steps: 100000000}", "rl.n_steps"),
    ("train: {max_peds: 100000000000}", "train.max_peds"),
    ("eval: {max_peds: 100000000000}", "eval.max_peds"),
    ("record: {per_dataset: 100000000000}", "record.per_dataset"),
    ("data: {min_control_points: 100000000}", "data.min_control_points"),
])
def test_a_value_that_sizes_memory_or_time_is_bounded(tmp_path, text, key):
    _refused(tmp_path, text, key)


@pytest.mark.parametrize(("field", "value"), [
    ("video_fps", 1e300), ("video_fps", 1e-300), ("frame_step", 10**12),
])
def test_a_scene_source_that_would_collapse_or_blow_up_the_scene_is_refused(tmp_path, field, value):
    raw = {"data": {"scenes": {"s": {"format": "social_gan", "file": "students003.txt", field: value}}},
           "features": {"scenes": ["s"]}, "train": {"scenes": ["s"]}, "eval": {"datasets": {"d": ["s"]}}}
    _refused(tmp_path, _dump(raw), f"data.scenes.s.{field}")


@pytest.mark.parametrize(("field", "value"), [("x_scale", 1e300), ("x_scale", 1e-300), ("y_scale", 1e300),
                                              ("y_offset", 1e300)])
def test_a_pixel_to_metre_map_out_of_range_is_refused(tmp_path, field, value):
    raw = {"data": {"scenes": {"s": {"format": "vsp", "file": "students003.vsp", "pixel_to_metre": {field: value}}}},
           "features": {"scenes": ["s"]}, "train": {"scenes": ["s"]}, "eval": {"datasets": {"d": ["s"]}}}
    _refused(tmp_path, _dump(raw), f"data.scenes.s.pixel_to_metre.{field}")


# ----------------------------------------------------------------------------- item 4: YAML
BOMB = "\n".join(["x0: &x0 [10, 25]"] + [f"x{i}: &x{i} [{', '.join([f'*x{i - 1}'] * 9)}]" for i in range(1, 10)]
                 + ["eval: {drift_segments: *x9}"])


def test_an_alias_bomb_fails_at_once_with_a_short_message(tmp_path):
    err = _refused(tmp_path, BOMB, "alias")
    assert len(err) < 600, err


def test_an_alias_bomb_inside_a_section_is_refused_too(tmp_path):
    lines = ["eval:", "  drift_segments: &b0 [10, 10, 10, 10, 10, 10, 10, 10, 10, 10]"]
    lines += [f"  b{i}: &b{i} [{', '.join([f'*b{i - 1}'] * 10)}]" for i in range(1, 8)]
    text = "\n".join(lines) + "\n"
    _refused(tmp_path, text, "alias")


def test_a_recursive_alias_is_refused(tmp_path):
    _refused(tmp_path, "eval: {drift_segments: &a [10, *a]}", "alias")


def test_merge_keys_work_and_a_local_key_overrides_the_merged_one(tmp_path):
    text = ("baselines:\n"
            "  social_force: &walk {preferred_speed: 1.3}\n"
            "  orca: {<<: *walk, time_horizon: 2.5}\n"
            "  potential_field:\n    <<: *walk\n    preferred_speed: 1.1\n")
    result, out, _ = _validate(tmp_path, text)
    assert result.exit_code == 0, result.output
    params = load_params(tmp_path / "params.yaml")
    assert params.baselines.orca.preferred_speed == 1.3 and params.baselines.orca.time_horizon == 2.5
    assert params.baselines.potential_field.preferred_speed == 1.1


def test_a_key_given_twice_is_still_refused_next_to_a_merge_key(tmp_path):
    text = "baselines:\n  social_force: &walk {tau: 0.5}\n  orca: {<<: *walk, time_horizon: 2.5, time_horizon: 3}\n"
    _refused(tmp_path, text, "'time_horizon' given twice")


@pytest.mark.parametrize("text", [
    "? [1, 2]\n: x\n",
    "eval:\n  datasets:\n    ? [a, b]\n    : [students003]\n",
    "eval: {datasets: {? {a: 1} : [students003]}}",
    "irl: {iterations: " + "9" * 5000 + "}",
    "eval: {drift_segments: " + "[" * 5000 + "]" * 5000 + "}",
    "!!python/object/apply:os.system ['touch /tmp/PWNED']",
    "eval: {bootstrap: !!binary aGVsbG8=}",
    "eval: {bootstrap: 2020-01-01}",
    "null: 1",
    "1: 2",
    "irl: {iterations: 3}\n\tbad: tab\n",
    "\x00\x01\x02",
    "eval: {datasets: !!set {a, b}}",
    "- a\n- b\n",
    "'unterminated",
    "eval: *nowhere",
    "eval: {datasets: {students001: &s [students001], zara: *s, zara: [crowds_zara01]}}",
])
def test_no_yaml_ends_in_a_traceback(tmp_path, text):
    _refused(tmp_path, text)


def test_an_error_never_echoes_more_than_a_few_hundred_characters(tmp_path):
    scenes = {f"scene{i}": {"format": "nope", "file": "x" * 300} for i in range(200)}
    err = _refused(tmp_path, _dump({"data": {"scenes": scenes}}), "data.scenes.scene0.format")
    assert "more" in err                                      # the rest counted, not printed


def test_a_params_file_larger_than_a_megabyte_is_refused(tmp_path):
    _refused(tmp_path, "# " + "x" * (2 << 20) + "\n{}\n", "larger than")


@pytest.mark.parametrize("value", ["9" * 5000, "[" * 5000, "*x", "? [1]\n: 2", "1.0e+300"])
def test_an_ablation_override_is_read_by_the_same_rules(value):
    from pipeline.tools.ablate import apply_overrides
    from socialnav.config import Params
    from socialnav.errors import InputError

    with pytest.raises(InputError) as err:
        apply_overrides(Params(), [f"eval.bootstrap={value}"])
    assert len(str(err.value)) < 2000 and "eval.bootstrap" in str(err.value)
