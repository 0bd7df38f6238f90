"""params.yaml validation: defaults in one place, misspelt or impossible values named."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from socialnav.config import ConfigError, Params, load_params, params_hash

REPO = Path(__file__).resolve().parents[1]


def _write(tmp_path: Path, raw: dict) -> Path:
    p = tmp_path / "params.yaml"
    p.write_text(yaml.safe_dump(raw))
    return p


def test_shipped_params_equal_the_defaults():
    assert load_params(REPO / "params.yaml") == Params()


def test_every_params_key_has_a_comment():
    in_registry = False   # data.scenes entries: their keys are documented in the comment block above them
    for lineno, line in enumerate((REPO / "params.yaml").read_text().splitlines(), 1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        indent = len(line) - len(line.lstrip(" "))
        if in_registry and indent > 2:
            continue
        in_registry = line.rstrip() == "  scenes:"
        if in_registry:
            continue
        is_section = not line.startswith(" ")
        if ":" in stripped and not is_section and not stripped.startswith("-") and not stripped.endswith(":"):
            key = stripped.split(":")[0]
            if key in {"students001", "zara", "students003"}:
                continue
            assert "#" in line, f"params.yaml:{lineno}: key {key!r} has no comment with its unit"


def test_misspelt_key_is_named(tmp_path):
    raw = Params().model_dump(mode="json", by_alias=True)
    raw["env"]["goal_raduis"] = 0.3
    with pytest.raises(ConfigError, match=r"env\.goal_raduis: unknown key"):
        load_params(_write(tmp_path, raw))


def test_unknown_section_is_named(tmp_path):
    with pytest.raises(ConfigError, match=r"trian: unknown key"):
        load_params(_write(tmp_path, {"trian": {}}))


@pytest.mark.parametrize("section,key,value,fragment", [
    ("env", "v_max", -1.0, "env.v_max"),
    ("env", "horizon_factor", 0.5, "env.horizon_factor"),
    ("features", "sets", ["risk", "rsik"], "unknown feature set"),
    ("features", "r2", 0.5, "r2"),
    ("train", "methods", ["irl_foo"], "unknown learned method"),
    ("data", "interpolation", "cubic", "data.interpolation"),
    ("data", "scenes", {"mine": {"format": "csv", "file": "mine.csv"}}, "data.scenes.mine.format"),
    ("eval", "baselines", ["magic"], "unknown baseline"),
    ("rl", "gamma", 1.5, "rl.gamma"),
    ("env", "heading_deltas_deg", [0.0, 10.0], "7 increasing"),
])
def test_impossible_values_are_named(tmp_path, section, key, value, fragment):
    raw = Params().model_dump(mode="json", by_alias=True)
    raw[section][key] = value
    with pytest.raises(ConfigError) as e:
        load_params(_write(tmp_path, raw))
    assert fragment in str(e.value) and str(tmp_path / "params.yaml") in str(e.value)


def test_bad_yaml_and_missing_file(tmp_path):
    p = tmp_path / "params.yaml"
    p.write_text("data: [unclosed")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_params(p)
    with pytest.raises(ConfigError, match="not found"):
        load_params(tmp_path / "nope.yaml")


def test_params_hash_changes_with_values():
    a = Params()
    b = Params.model_validate({"env": {"goal_radius": 0.4}})
    assert params_hash(a) == params_hash(Params()) and params_hash(a) != params_hash(b)


def test_compare_crowds_lists_only_the_other_crowds():
    from socialnav.config import EvalConfig

    assert EvalConfig().compare_crowds == ["reactive"] and EvalConfig(compare_crowds=[]).compare_crowds == []
    assert EvalConfig(crowd="reactive", compare_crowds=["replay"]).compare_crowds == ["replay"]
    with pytest.raises(ValueError, match=r"compare_crowds: 'reactive' is eval.crowd itself"):
        EvalConfig(crowd="reactive")
    with pytest.raises(ValueError, match="compare_crowds"):
        EvalConfig(compare_crowds=["reactive", "reactive"])
    with pytest.raises(ValueError, match="compare_crowds"):
        EvalConfig(compare_crowds=["sideways"])


def test_each_section_is_the_model_its_registry_entry_names():
    # A trainer's and a controller's parameters live beside their code; Params and its baselines section are
    # made of the models the registry names, so the two cannot drift apart.
    from socialnav.config import BaselinesConfig, Section
    from socialnav.methods import BASELINES, SECTION_MODELS, TRAINERS, resolve

    for section, ref in SECTION_MODELS.items():
        model = resolve(ref)
        assert issubclass(model, Section) and Params.model_fields[section].annotation is model, section
        assert not ref.startswith("socialnav.config"), f"{section}: its model belongs beside its code"
    assert {t.section for t in TRAINERS.values()} | {"rl"} == set(SECTION_MODELS)
    configured = {b.params_section: resolve(b.params_model) for b in BASELINES.values() if b.params_section}
    assert {k: f.annotation for k, f in BaselinesConfig.model_fields.items()} == configured
    assert list(configured) == ["potential_field", "social_force", "orca"]
    assert isinstance(Params().baselines.orca, configured["orca"])


def test_a_baselines_section_with_a_misspelt_key_is_named(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump({"baselines": {"orca": {"time_horizn": 3.0}}}))
    with pytest.raises(ConfigError, match=r"baselines\.orca\.time_horizn"):
        load_params(path)
