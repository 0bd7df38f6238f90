"""Every params value that sizes time or memory has an upper bound (issue 32): a walk over the whole schema.

Every integer (a count: iterations, epochs, steps, units, rollouts, pedestrians, frames, seeds ...) must carry
an upper bound, and so must every list and map (each entry is work: a stage, a scene, an evaluation). Floats
are rates, weights and lengths, which size nothing but ``rl.horizon_s`` (bounded). A new unbounded count fails
here with its key.
"""

from __future__ import annotations

import typing

import annotated_types as at
import pytest
from pydantic import BaseModel, ValidationError

from socialnav.config import Params

# Lists bounded by their validator instead of a max_length: key -> why.
BOUNDED_BY_VALIDATOR = {
    "env.heading_deltas_deg": "exactly seven headings",
    "env.speed_deltas": "exactly five speeds",
    "features.sets": "distinct names of the five feature sets",
}


def _leaves(model: type[BaseModel], prefix: str = ""):
    for name, field in model.model_fields.items():
        args = typing.get_args(field.annotation) or (field.annotation,)
        nested = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
        if nested and not any(typing.get_origin(a) in (list, dict) for a in args):
            for sub in nested:
                yield from _leaves(sub, f"{prefix}{name}.")
        else:
            yield f"{prefix}{name}", field


def _kinds(annotation) -> set:
    """The container / scalar kinds an annotation admits (Optional and Annotated unwrapped)."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _kinds(typing.get_args(annotation)[0])
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        return set().union(*(_kinds(a) for a in typing.get_args(annotation)))
    if origin in (list, dict):
        return {origin}
    return {annotation}


def _has_upper_bound(field, kinds: set) -> bool:
    marks = (at.MaxLen,) if kinds & {list, dict} else (at.Le, at.Lt)
    return any(isinstance(m, marks) for m in field.metadata)


def unbounded() -> list[str]:
    out = []
    for key, field in _leaves(Params):
        kinds = _kinds(field.annotation)
        sized = kinds & {int, list, dict} and bool not in kinds
        if sized and key not in BOUNDED_BY_VALIDATOR and not _has_upper_bound(field, kinds):
            out.append(key)
    return out


def test_every_count_list_and_map_of_the_schema_has_an_upper_bound():
    assert unbounded() == []


def test_the_walk_reaches_the_imitation_learners_counts():
    keys = {k for k, _ in _leaves(Params)}
    assert {"bc.epochs", "bc.batch_size", "gail.agent_rollouts", "airl.rl_updates_per_iter",
            "baselines.orca.preferred_speed", "eval.datasets"} <= keys


@pytest.mark.parametrize(("key", "value"), [
    ("bc.epochs", 10**9), ("gail.iterations", 10**9), ("airl.rl_updates_per_iter", 10**9),
    ("bc.batch_size", 10**8), ("gail.agent_rollouts", 10**5), ("airl.disc_steps", 10**6),
    ("gail.disc_hidden", 10**6), ("airl.shaping_hidden", 5000), ("bc.patience", 10**6),
])
def test_the_probes_values_are_refused_naming_the_key(key, value):
    # issue 32's probe: socialnav validate accepted these.
    section, name = key.split(".")
    with pytest.raises(ValidationError, match=name):
        Params.model_validate({section: {name: value}})


def test_the_bounds_admit_their_limits():
    p = Params.model_validate({"bc": {"epochs": 10_000, "batch_size": 1_000_000},
                               "gail": {"agent_rollouts": 100, "disc_hidden": 4096},
                               "airl": {"rl_updates_per_iter": 100_000, "iterations": 10_000}})
    assert (p.bc.epochs, p.gail.agent_rollouts, p.airl.rl_updates_per_iter) == (10_000, 100, 100_000)
