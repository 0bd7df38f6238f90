"""params.yaml spells every key of every config model with its default, so it documents them all.

Every field of every section, and of the models nested in a section (``baselines.*``), is a key of
params.yaml; the file validates to exactly the defaults. The entries of the scene registry
(``data.scenes.<name>``) are values, not keys of a model: the six UCY entries spell only what
differs from an entry's defaults, and the comment above them names every key an entry can have.
"""

from __future__ import annotations

import types
import typing
from pathlib import Path

import pytest
import yaml
from pydantic import BaseModel

from socialnav.config import Params, PixelToMetre, SceneSource, load_params

PARAMS = Path(__file__).resolve().parents[1] / "params.yaml"


def _model(annotation: object) -> type[BaseModel] | None:
    """The model class of a field's annotation (``X`` or ``X | None``, not ``dict[str, X]``), else None."""
    union = typing.get_origin(annotation) in (typing.Union, types.UnionType)
    for t in (annotation, *(typing.get_args(annotation) if union else ())):
        if isinstance(t, type) and issubclass(t, BaseModel):
            return t
    return None


def missing_keys(raw: dict, model: type[BaseModel], prefix: str = "") -> list[str]:
    """Dotted names of the fields of ``model`` (recursively through nested models) that ``raw`` lacks."""
    out = []
    for name, field in model.model_fields.items():
        key = field.alias or name
        if key not in raw:
            out.append(prefix + key)
        elif (sub := _model(field.annotation)) is not None and isinstance(raw[key], dict):
            out += missing_keys(raw[key], sub, f"{prefix}{key}.")
    return out


def test_params_yaml_spells_every_key_of_every_section():
    raw = yaml.safe_load(PARAMS.read_text())
    assert missing_keys(raw, Params) == []


def test_params_yaml_is_exactly_the_defaults():
    assert load_params(PARAMS) == Params()
    raw = yaml.safe_load(PARAMS.read_text())
    defaults = Params().model_dump(mode="json", by_alias=True)
    defaults["data"]["scenes"] = raw["data"]["scenes"]          # entries spell only their non-defaults
    assert raw == defaults
    assert {n: SceneSource.model_validate(s) for n, s in raw["data"]["scenes"].items()} == Params().data.scenes


def test_the_registry_comment_names_every_key_a_scene_entry_can_have():
    comments = "\n".join(line for line in PARAMS.read_text().splitlines() if line.lstrip().startswith("#"))
    keys = [*SceneSource.model_fields, *PixelToMetre.model_fields]
    assert [k for k in keys if k not in comments] == []


@pytest.mark.parametrize("section,key", [("runner", "workers"), ("baselines", "social_force")])
def test_a_missing_key_is_named(section, key):
    raw = yaml.safe_load(PARAMS.read_text())
    del raw[section][key]
    assert missing_keys(raw, Params) == [f"{section}.{key}"]
    raw = yaml.safe_load(PARAMS.read_text())
    del raw["baselines"]["social_force"]["lambda"]        # an aliased field of a nested model
    assert missing_keys(raw, Params) == ["baselines.social_force.lambda"]
