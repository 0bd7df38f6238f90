"""``baselines`` and ``eval``: the hand-made controllers' constants and the evaluation protocol."""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Literal, get_args

from pydantic import AfterValidator, Field, create_model, field_validator, model_validator

from socialnav.config.base import (
    MAX_BOOTSTRAP,
    MAX_LIST,
    MAX_PEDS,
    MAX_SEGMENT_FRAMES,
    MAX_SEGMENTS,
    BaselineNames,
    DatasetName,
    SceneName,
    Section,
    _short,
    _unique,
)
from socialnav.methods import BASELINES, DEFAULT_BASELINES, PLUGIN_ERRORS, PLUGIN_WHERE, resolve


def controller_sections() -> dict[str, type[Section]]:
    """``{params_section: model}`` of every configured baseline in the registry (``MethodSpec.params_section`` and
    ``params_model``, a plugin's included), in registry order. A plugin's model that cannot be loaded, or is no
    :class:`Section`, is left out and kept in ``socialnav.methods.PLUGIN_ERRORS`` (validate stops on it)."""
    out: dict[str, type[Section]] = {}
    for spec in BASELINES.values():
        if spec.params_section is None or spec.params_model is None:
            continue
        try:
            model = resolve(spec.params_model)
            if not (isinstance(model, type) and issubclass(model, Section)):
                raise TypeError(f"{spec.params_model} is no socialnav.config.Section")
        except Exception as e:  # noqa: BLE001 - a plugin's own code failing is that plugin's error
            if spec.name not in PLUGIN_WHERE:
                raise     # a built-in entry: a bug here, not bad input
            PLUGIN_ERRORS.append(f"{PLUGIN_WHERE[spec.name]}: baseline {spec.name}'s params_model "
                                 f"{spec.params_model}: cannot be loaded: {type(e).__name__}: {e}")
            continue
        out[spec.params_section] = model
    return out


if TYPE_CHECKING:
    class BaselinesConfig(Section):
        """Typed by section at run time; here every section is a :class:`Section`."""

        def __getattr__(self, name: str) -> Section: ...
else:
    # One field per configured baseline, of the model its registry entry names: a controller's parameters live
    # beside its code, and a plugin's baseline brings its own section.
    BaselinesConfig = create_model(
        "BaselinesConfig", __base__=Section, __module__=__name__,
        __doc__="``baselines``: each configured controller's parameters (its model: MethodSpec.params_model).",
        **{name: (model, Field(default_factory=model)) for name, model in controller_sections().items()})


Crowd = Literal["replay", "reactive"]   # eval.crowd's choices (docs/method.md §6 "Reactive crowd")
DEFAULT_COMPARE_CROWDS: tuple[Crowd, ...] = ("reactive",)
CROWDS: tuple[str, ...] = get_args(Crowd)


class EvalConfig(Section):
    """Evaluation (docs/method.md §6)."""

    def scenes_of(self, dataset: str) -> list[str]:
        """The scenes pooled in ``dataset``; InputError naming the datasets of eval.datasets otherwise."""
        if dataset not in self.datasets:
            from socialnav.errors import InputError, shown

            raise InputError(f"unknown dataset {shown(dataset, 80)}; eval.datasets has {shown(sorted(self.datasets))}")
        return list(self.datasets[dataset])

    datasets: dict[DatasetName, Annotated[list[SceneName], Field(max_length=MAX_LIST)]] = Field(
        default_factory=lambda: {
            "students001": ["students001"],
            "zara": ["crowds_zara01", "crowds_zara02", "crowds_zara03"],
            "students003": ["students003"],
        },
        max_length=MAX_LIST,
        description="evaluation dataset -> scenes pooled in it; names: NAME_PATTERN (a dataset is a dvc.yaml "
        "stage and a folder)",
    )
    baselines: BaselineNames = Field(default_factory=lambda: list(DEFAULT_BASELINES), max_length=MAX_LIST,
                                 description="baseline controllers to evaluate (learned methods: train.methods)")
    drift_segments: Annotated[list[Annotated[int, Field(ge=1, le=MAX_SEGMENT_FRAMES)]],
                              AfterValidator(_unique("drift segment"))] = Field(
        default_factory=lambda: [10, 25, 50, 100, 200], min_length=1, max_length=MAX_SEGMENTS,
        description="drift segment lengths S_T, frames: 1 .. 32 distinct lengths, each 1 .. 10000 (one drift "
        "rollout of every episode each)")
    intimate: float = Field(0.45, gt=0, le=100.0, description="intimate-space radius, m (<= 100)")
    personal: float = Field(1.2, gt=0, le=100.0, description="personal-space radius, m (<= 100)")
    bootstrap: int = Field(1000, ge=10, le=MAX_BOOTSTRAP, description="bootstrap resamples over episodes, "
                           "10 .. 100000 (time grows with resamples x episodes)")
    confidence: float = Field(0.95, gt=0, lt=1)
    max_peds: int | None = Field(None, ge=1, le=MAX_PEDS, description="evaluate only the first N pedestrians per "
                                 "scene, 1 .. 1e6")
    # The crowd of the evaluation episodes (docs/method.md §6 "Reactive crowd"; socialnav.env.crowd). Training replays.
    crowd: Crowd = Field("replay", description="replay: the pedestrians follow the data "
                                                 "(the paper's protocol); reactive: they step round the agent")
    crowd_reaction_distance: float = Field(2.0, gt=0, le=100.0, description="reactive: a pedestrian farther than "
                                           "this from the agent follows its recording, m (<= 100)")
    crowd_rejoin_time: float = Field(1.0, gt=0, le=100.0, description="reactive: time constant of a pedestrian's "
                                     "return to its recorded path, s (<= 100)")
    compare_crowds: Annotated[list[Crowd], AfterValidator(_unique("crowd"))] = Field(
        default_factory=lambda: list(DEFAULT_COMPARE_CROWDS), max_length=2,
        description="crowds every method is evaluated against besides eval.crowd (stages compare_learned, "
        "compare_baseline: outcomes only, no drift, ADE/FDE or recordings); the report sets the protocols side by "
        "side. [] : none")

    @model_validator(mode="after")
    def _other_crowds(self) -> EvalConfig:
        if self.crowd in self.compare_crowds:
            raise ValueError(f"compare_crowds: {self.crowd!r} is eval.crowd itself (the main evaluation); list only "
                             "the other crowds, or []")
        return self

    @field_validator("datasets")
    @classmethod
    def _scenes(cls, v: dict[str, list[str]]) -> dict[str, list[str]]:
        for name, scenes in v.items():
            if not scenes or len(set(scenes)) != len(scenes):
                raise ValueError(f"dataset {name!r}: expected distinct scenes, got {_short(scenes)}")
        return v
