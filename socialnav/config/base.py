"""The schema's foundations: the bounds every section checks, the name rules, the validators of method and
name lists, and :class:`Section`, the base of every section."""

from __future__ import annotations

import re
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, field_validator

from socialnav.methods import (
    BASELINES,
    FEATURE_SETS,
    KNOWN,
    LEARNED,
    SCHEDULED_FORM,
    TRAINERS,
    is_learned,
    method_spec,
)

MAX_SEED = 2**32 - 1   # numpy's SeedSequence and torch.Generator both take it
# Every name that becomes part of a file name or of a dvc.yaml command (scene, evaluation dataset, method,
# feature set): letters, digits, '_', '.', '-', starting with a letter or a digit, at most 64 characters and
# no '..'. No shell metacharacter, space, slash or path step can reach `dvc repro` from params.yaml.
NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}"
NAME_RULE = ("1-64 letters, digits, '_', '.', '-', starting with a letter or digit, no '..' (it becomes a file "
             "name and a DVC stage's address)")
# Bounds of the values that size memory or time (each Field says which it sizes).
MAX_SEEDS = 64                 # train.seeds: one training stage per method and seed (DVC plans them all)
MAX_HIDDEN = 4096              # rl.hidden, irl.reward_hidden: a 4096 x 4096 layer is 64 MB of float32
MAX_BOOTSTRAP = 100_000        # eval.bootstrap: time grows with resamples x episodes
MAX_COUNT_CAP = 255            # features.count_cap: counts are stored as uint8
MAX_SEGMENTS = 32              # eval.drift_segments: one drift rollout of every episode each
MAX_SEGMENT_FRAMES = 10_000    # a drift segment of 400 s at 25 fps
MAX_FPS = 1000.0               # data.fps, video_fps: frames per second
# Bounds a float32 optimiser can take. A learning rate above 10 moves every weight by more than its scale in one
# step, so nothing trains; the float32 weights overflow within a few steps above ~1e30, and torch refuses a
# scalar above 3.4e38 outright (an exception, not a message). Loss weights (L2, entropy, value) multiply a loss
# of order 1: 1e4 keeps their product far inside float32. Every other float is finite and |x| <= 1e6 unless its
# own Field says less (Section._bounded), so no product of two of them overflows float32.
MAX_LR = 10.0
MAX_WEIGHT = 1e4
MAX_FLOAT = 1e6
MAX_PEDS = 1_000_000           # train.max_peds, eval.max_peds
MAX_LIST = 1000                # scenes in a list, registered scenes, evaluation datasets, methods in a list
MAX_ITERATIONS = 10_000        # irl.iterations, bc.epochs, gail.iterations, airl.iterations: a checkpoint each
# Each trainer section's budget key (socialnav.methods.TrainerSpec: irl.iterations, bc.epochs, ...): what
# benchmark.budget may set for the folds' runs.
BUDGET_SECTIONS: dict[str, str] = {t.section: t.budget for t in TRAINERS.values()}
MAX_UPDATES = 100_000          # policy-solver updates per iteration (irl, gail, airl.rl_updates_per_iter)
MAX_STEPS = 10_000             # gradient steps per iteration on the same batch (irl.reward_steps, disc_steps)
MAX_BATCH = 1_000_000          # bc.batch_size: decisions per minibatch (memory: batch x features floats)
MAX_ROLLOUTS = 100             # gail, airl.agent_rollouts: each a lock-step rollout of every training pedestrian
BASELINE_METHODS = tuple(BASELINES)
METHODS = KNOWN   # the registry's named methods (scheduled baselines <controller>_k<N> come on top)


def feature_set_of(method: str) -> str:
    """The feature set a learned method reads (``socialnav.methods``); ValueError otherwise."""
    if not is_learned(method):
        raise ValueError(f"unknown learned method {method!r}; expected one of {list(LEARNED)}")
    feature_set = method_spec(method).feature_set
    assert feature_set is not None   # every learned method names its feature set (socialnav.methods)
    return feature_set


def _methods(what: str, *, learned: bool | None) -> AfterValidator:
    """Validator of a list of method names (``socialnav.methods``): known, of the right kind, none twice."""

    def check(values: list[str]) -> list[str]:
        bad = []
        for v in values:
            try:
                spec = method_spec(v)
            except ValueError:
                known = list(LEARNED) if learned else list(BASELINES) if learned is False else list(KNOWN)
                bad.append(f"unknown {what} {v!r}; expected one of {known}"
                           + ("" if learned else f" or {SCHEDULED_FORM}"))
                continue
            if learned is not None and spec.learned != learned:
                bad.append(f"{v!r} is {'a learned method' if spec.learned else 'a baseline'}, not a {what}")
        if bad:
            raise ValueError("; ".join(bad))
        return _unique(what)(values)

    return AfterValidator(check)


def _known(names: tuple[str, ...], what: str) -> AfterValidator:
    """Validator of a list of names: every one must be in ``names``, none twice."""

    def check(values: list[str]) -> list[str]:
        unknown = [v for v in values if v not in names]
        if unknown:
            raise ValueError(f"unknown {what}(s) {_short(unknown)}; expected some of {list(names)}")
        return _unique(what)(values)

    return AfterValidator(check)


def _short(value: object, limit: int = 200) -> str:
    """``repr(value)`` cut to ``limit`` characters (error messages never echo a whole input)."""
    from socialnav.errors import shown

    return shown(value, limit)


def check_name(name: object, what: str, pattern: str = NAME_PATTERN, rule: str = NAME_RULE) -> str:
    """``name`` if it matches ``pattern`` (:data:`NAME_PATTERN`) and has no '..'; ValueError naming what it is and
    ``rule`` otherwise."""
    if not isinstance(name, str) or not re.fullmatch(pattern, name) or ".." in name:
        raise ValueError(f"{what} name {_short(name, 80)}: expected {rule}")
    return name


def _name(what: str) -> AfterValidator:
    return AfterValidator(lambda v: check_name(v, what))


def _unique(what: str):
    def check(values: list[str]) -> list[str]:
        if len(set(values)) != len(values):
            raise ValueError(f"duplicate {what}(s) in {_short(values)}")
        return values

    return check


SceneName = Annotated[str, _name("scene")]
DatasetName = Annotated[str, _name("dataset")]
FeatureSetNames = Annotated[list[Annotated[str, _name("feature set")]], _known(FEATURE_SETS, "feature set")]
LearnedNames = Annotated[list[Annotated[str, _name("method")]], _methods("learned method", learned=True)]
BaselineNames = Annotated[list[Annotated[str, _name("method")]], _methods("baseline", learned=False)]


class Section(BaseModel):
    """Base of every section: unknown keys are errors, models are immutable, values are not coerced.

    ``strict``: a YAML ``true`` or ``"5"`` is not an integer and ``1`` is not a boolean (an int is
    still a float); ``allow_inf_nan=False``: every float is finite (``.inf`` / ``.nan`` are errors).
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    @field_validator("*")
    @classmethod
    def _bounded(cls, value: object) -> object:
        """Every float (alone or in a list) is within ±:data:`MAX_FLOAT`: 1e300 fails here, not in torch."""
        items = value if isinstance(value, (list, tuple)) else [value]
        big = [v for v in items if isinstance(v, float) and abs(v) > MAX_FLOAT]
        if big:
            raise ValueError(f"{big[0]:g} is out of range: every float parameter is within ±{MAX_FLOAT:g} (a "
                             "float32 network must take the products of two of them)")
        return value
