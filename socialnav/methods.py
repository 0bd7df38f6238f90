"""The method registry: every method the pipeline trains or evaluates, by name, and what it is.

A method is a name in params.yaml (``train.methods``, ``eval.baselines``, ``record.methods``) and a
:class:`MethodSpec` here; every other module asks the spec (``method_spec(name)``) instead of
reading rules into the name. This module is pure data (no numpy, no torch), so the config layer
can validate names with it.

- Learned methods (``learned``): trained by the `train` stage per seed, evaluated from the
  checkpoint that `select` picks. ``irl_<feature set>`` is deterministic MEDIRL on that feature
  set (docs/method.md §4); ``rl_risk`` is the same policy solver with the hand-made reward. The
  imitation learners on the same features and policy net (``socialnav.il``): ``bc_<feature set>``
  (behaviour cloning), ``gail_risk`` (Ho & Ermon 2016) and ``airl_risk`` (Fu et al. 2018, whose
  learned reward g(s) is recorded like MEDIRL's).
- Baselines: the hand-made controllers of docs/method.md §5, deciding every frame, and the same
  velocity controllers deciding on the learned policies' schedule, ``<controller>_k<N>``: a
  decision every N frames (and at the events of ``env.decide_on``), the action held in between,
  exactly as a learned policy with ``env.control_every`` = N (``potential_field_k10``).
"""

from __future__ import annotations

import importlib
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

FEATURE_SETS = ("risk", "risk_ext", "sam_gc", "vasquez_f1_gc", "vasquez_f3_gc", "risk_ttc")
DEFAULT_FEATURE_SETS = FEATURE_SETS   # features.sets by default: the paper's five and risk_ttc (irl_risk_ttc)
CONTROLLERS = ("potential_field", "social_force", "orca", "straight_to_goal", "keep_course", "ground_truth")
# The velocity controllers (they act through the action adapter), which can also decide on a schedule.
SCHEDULABLE = ("potential_field", "social_force", "orca", "straight_to_goal")
SCHEDULED_FORM = (f"<controller>_k<N> (a decision every N frames, 1 <= N <= 999; a controller of "
                  f"{list(SCHEDULABLE)})")
_SCHEDULED = re.compile(r"(?P<controller>[a-z_]+)_k(?P<every>[1-9][0-9]{0,2})")
Colour = tuple[int, int, int, int]   # RGBA, 0 .. 255
# The report's groups of methods, in the order of its tables (MethodSpec.group).
GROUPS = ("learned reward", "hand-made reward", "imitation", "baseline")
# The demonstrations a learned method can train on (``train.demonstrations``, MethodSpec.demonstrations): every
# one, or those whose own motion touches no other disc.
DEMONSTRATIONS = ("all", "no_contact")


@dataclass(frozen=True)
class SelectionRule:
    """A checkpoint-selection rule (``socialnav.selection``): which history row of a run is kept.

    Calling it on a run's history rows returns the best one: among the rows with an SVF difference (and, when
    ``needs`` is set, a finite value of that column), the smallest ``key(row)`` (smaller is better; every key
    ends with the iteration, so ties go to the earliest). ValueError if no row qualifies.

    Attributes:
        name: the rule's name (``train.select_by``, ``selected.json``'s ``select_by``).
        key: the sort key of a history row.
        needs: a column the rule reads beyond the common ones (``HISTORY_COLUMNS``), or None.
        across: the rule that picks the best seed among the seeds' choices (None: this one). Behaviour
            cloning's held-out pedestrians differ per seed, so its losses do not compare across seeds.
    """

    name: str
    key: Callable[[Mapping[str, float]], tuple]
    needs: str | None = None
    across: str | None = None

    def __call__(self, rows: Sequence[dict]) -> dict:
        rows = [r for r in rows if not math.isnan(r["svf_diff"])]
        if not rows:
            raise ValueError("no iteration with an SVF difference")
        if self.needs is not None:
            if any(self.needs not in r for r in rows):
                raise ValueError(f"no column {self.needs} (selection rule {self.name} is for runs that log it)")
            rows = [r for r in rows if not math.isnan(r[self.needs])]
            if not rows:
                raise ValueError(f"no iteration with a {self.needs}")
        return min(rows, key=self.key)


SELECTION_RULES: dict[str, SelectionRule] = {r.name: r for r in (
    # The smallest SVF difference (paper Sec. V-B).
    SelectionRule("svf_diff", lambda r: (r["svf_diff"], r["iteration"])),
    # The highest goal rate of the greedy rollout of the training pedestrians, ties to the smaller SVF difference.
    SelectionRule("goal_rate", lambda r: (-r["goal_rate"], r["svf_diff"], r["iteration"])),
    # The lowest held-out cross-entropy (behaviour cloning's early stopping); seeds compared by goal rate.
    SelectionRule("bc_val_loss", lambda r: (r["bc_val_loss"], r["iteration"]), needs="bc_val_loss",
                  across="goal_rate"),
)}


@dataclass(frozen=True)
class TrainerSpec:
    """How the `train` stage builds and budgets a learned method's trainer (``socialnav.runs``).

    Attributes:
        name: the trainer's name (``medirl``, ``rl``, ``bc``, ``gail``, ``airl``).
        factory: ``"module:attribute"`` of the trainer class (the ``socialnav.training.Trainer`` protocol), imported
            only when a trainer is built (this module stays free of torch). It is called as
            ``factory(scene, expert, env, features, <section>, rl, rng=, generator=, device=, **options)``.
        section: its params section (``irl``, ``bc``, ...): part of the run fingerprint and of ``run.json``, and
            the train stages' params in dvc.yaml.
        budget: the key of ``section`` that counts the iterations `train` runs (left out of the fingerprint, so
            raising it extends a run).
        learns_reward: its checkpoints carry a learned reward net (``reward``), recorded along the evaluation
            episodes: MEDIRL's R, AIRL's g.
        options: keyword arguments of ``factory`` beyond the common ones, as ``(name, value)`` pairs.
    """

    name: str
    factory: str
    section: str
    budget: str
    learns_reward: bool
    options: tuple[tuple[str, object], ...] = ()

    def load(self) -> Callable:
        """The trainer class named by ``factory``."""
        return _load(self.factory)


def _load(ref: str) -> Callable:
    """The object ``"module:attribute"`` names."""
    module, _, attr = ref.partition(":")
    return getattr(importlib.import_module(module), attr)


resolve = _load   # a registry reference ``"module:attribute"`` to the object (socialnav.config builds on it)


TRAINERS: dict[str, TrainerSpec] = {t.name: t for t in (
    TrainerSpec("medirl", "socialnav.irl.medirl:Medirl", "irl", "iterations", True, (("learn_reward", True),)),
    TrainerSpec("rl", "socialnav.irl.medirl:Medirl", "irl", "iterations", False, (("learn_reward", False),)),
    TrainerSpec("bc", "socialnav.il.bc:BehaviourCloning", "bc", "epochs", False),
    TrainerSpec("gail", "socialnav.il.adversarial:Gail", "gail", "iterations", False),
    TrainerSpec("airl", "socialnav.il.adversarial:Airl", "airl", "iterations", True),
)}
# Each params section of a trainer, and rl (the policy solver every trainer runs), with the model that validates
# it: beside the code that reads it, torch-free (socialnav.config.Params has one field per section, of this model;
# tests/test_config.py checks they agree).
SECTION_MODELS: dict[str, str] = {
    "irl": "socialnav.irl.params:IrlConfig", "rl": "socialnav.rl.params:RlConfig",
    "bc": "socialnav.il.params:BcConfig", "gail": "socialnav.il.params:GailConfig",
    "airl": "socialnav.il.params:AirlConfig",
}
_GREY: Colour = (250, 250, 250, 255)   # a name that is no method


@dataclass(frozen=True)
class MethodSpec:
    """What a method is: how it is trained (if at all), how it decides, how it is shown.

    Attributes:
        name: the name in params.yaml.
        learned: trained by the `train` stage (per seed) and evaluated from a checkpoint.
        feature_set: the feature set a learned policy reads (None for baselines).
        trainer: how it is trained (:class:`TrainerSpec`: medirl, a learned reward, docs/method.md §4; rl, the
            hand-made reward; bc, gail, airl, ``socialnav.il``); None for baselines.
        controller: the hand-made controller of a baseline (None for learned methods).
        decide_every: frames per decision of a scheduled baseline (None: it decides every frame; a learned
            policy decides every ``env.control_every`` frames).
        demonstrations: the demonstrations it trains on, its own choice (one of :data:`DEMONSTRATIONS`), None:
            ``train.demonstrations``.
        select_by: the method's own checkpoint-selection rule (:class:`SelectionRule`), None: ``train.select_by``.
            bc: the lowest held-out loss (behaviour cloning's early stopping); gail, airl: the highest training
            goal rate (their papers keep the final policy; adversarial training is not monotone, so the last
            iteration is a draw of the oscillation, and the goal rate is this project's alternative rule).
        colour: its RGBA colour in recordings and the viewer (each registry method its own).
        group: its group in the report (:data:`GROUPS`).
        factory: a baseline controller's class, ``"module:attribute"``, imported only when it is built
            (``socialnav.control.registry.make_controller``). It is called as ``factory(env)``, or as
            ``factory(env, <section>)`` with ``params_section``.
        params_section: the key of params.yaml's ``baselines`` section that configures a baseline controller
            (``potential_field``, ``social_force``, ``orca``), None: it takes no parameters.
        params_model: the model of that section, ``"module:Class"`` (a ``socialnav.config.Section``, torch-free,
            beside its controller): ``socialnav.config.BaselinesConfig`` has a field of it per configured baseline.
    """

    name: str
    learned: bool
    feature_set: str | None = None
    trainer: TrainerSpec | None = None
    controller: str | None = None
    decide_every: int | None = None
    demonstrations: str | None = None
    select_by: SelectionRule | None = None
    colour: Colour = _GREY
    group: str = "baseline"
    factory: str | None = None
    params_section: str | None = None
    params_model: str | None = None

    def __post_init__(self) -> None:
        if self.demonstrations is not None and (not self.learned or self.demonstrations not in DEMONSTRATIONS):
            raise ValueError(f"method {self.name}: demonstrations {self.demonstrations!r}; expected one of "
                             f"{list(DEMONSTRATIONS)}, on a learned method")

    @property
    def learns_reward(self) -> bool:
        """Its checkpoints carry a learned reward net (recorded in the recordings): MEDIRL's R, AIRL's g."""
        return self.trainer is not None and self.trainer.learns_reward

    def load_controller(self) -> Callable:
        """A baseline's controller class (``factory``); ValueError for a learned method or a scheduled name."""
        if self.factory is None:
            raise ValueError(f"{self.name} has no controller class of its own (a learned method, or a scheduled "
                             "baseline: its controller's)")
        return _load(self.factory)

    def trained_by(self) -> TrainerSpec:
        """Its trainer; ValueError for a baseline (it is evaluated, not trained)."""
        if self.trainer is None:
            raise ValueError(f"{self.name} is a baseline: it is evaluated, not trained")
        return self.trainer

    def policy_features(self) -> str:
        """The feature set its policy reads; ValueError for a baseline."""
        if self.feature_set is None:
            raise ValueError(f"{self.name} is a baseline: it reads no feature set")
        return self.feature_set

    def rule(self, default: str) -> SelectionRule:
        """Its selection rule: its own (``select_by``) or the rule named ``default`` (``train.select_by``)."""
        return self.select_by or SELECTION_RULES[default]

    def trains_on(self, default: str) -> str:
        """The demonstrations it trains on: its own (``demonstrations``) or ``default`` (``train.demonstrations``)."""
        return self.demonstrations or default


def _learned(name: str, feature_set: str, trainer: str, colour: Colour, group: str,
             select_by: str | None = None, demonstrations: str | None = None) -> MethodSpec:
    return MethodSpec(name, True, feature_set=feature_set, trainer=TRAINERS[trainer], colour=colour, group=group,
                      select_by=None if select_by is None else SELECTION_RULES[select_by],
                      demonstrations=demonstrations)


LEARNED: dict[str, MethodSpec] = {s.name: s for s in (
    _learned("irl_risk", "risk", "medirl", (250, 220, 80, 255), "learned reward"),
    _learned("irl_risk_ext", "risk_ext", "medirl", (255, 120, 200, 255), "learned reward"),
    _learned("irl_sam_gc", "sam_gc", "medirl", (120, 230, 230, 255), "learned reward"),
    _learned("irl_vasquez_f1_gc", "vasquez_f1_gc", "medirl", (200, 160, 255, 255), "learned reward"),
    _learned("irl_vasquez_f3_gc", "vasquez_f3_gc", "medirl", (255, 170, 90, 255), "learned reward"),
    _learned("irl_risk_ttc", "risk_ttc", "medirl", (120, 255, 160, 255), "learned reward"),   # beyond the paper
    # irl_risk_ttc on the demonstrations that touch no other disc, keeping its best training goal rate, whatever
    # train.demonstrations and select_by say: the two levers that helped together (docs/ablations.md).
    _learned("irl_risk_ttc_nc", "risk_ttc", "medirl", (40, 190, 110, 255), "learned reward", "goal_rate",
             "no_contact"),
    # Its reward is hand-made, so nothing drives its SVF difference down: the paper's rule can keep an untrained
    # iteration (one that never reaches a goal). It keeps its best training goal rate.
    _learned("rl_risk", "risk", "rl", (255, 255, 255, 255), "hand-made reward", "goal_rate"),
    _learned("bc_risk", "risk", "bc", (140, 220, 110, 255), "imitation", "bc_val_loss"),
    _learned("bc_risk_ext", "risk_ext", "bc", (100, 170, 255, 255), "imitation", "bc_val_loss"),
    _learned("gail_risk", "risk", "gail", (240, 90, 90, 255), "imitation", "goal_rate"),
    _learned("airl_risk", "risk", "airl", (190, 190, 120, 255), "learned reward", "goal_rate"),
)}
_BASELINE_COLOURS: dict[str, Colour] = {
    "potential_field": (170, 120, 80, 255), "social_force": (160, 160, 160, 255), "orca": (90, 200, 170, 255),
    "straight_to_goal": (230, 140, 60, 255), "keep_course": (150, 110, 200, 255), "ground_truth": (210, 210, 210, 255)}
# The defaults of params.yaml's method lists, here once (socialnav.config reads them; params.yaml spells them, and
# tests/test_params_complete.py checks that it does): train.methods, eval.baselines and benchmark.baselines, and
# benchmark.methods (the learned methods whose cost a five-fold run can carry).
DEFAULT_LEARNED = ("irl_risk", "irl_sam_gc", "irl_vasquez_f1_gc", "irl_vasquez_f3_gc", "rl_risk", "irl_risk_ext",
                   "irl_risk_ttc", "irl_risk_ttc_nc", "bc_risk", "gail_risk", "airl_risk")
BENCHMARK_LEARNED = ("irl_risk", "irl_sam_gc", "rl_risk", "bc_risk", "gail_risk", "irl_risk_ttc_nc")
DEFAULT_BASELINES = (*CONTROLLERS, *(f"{c}_k10" for c in SCHEDULABLE))
_CONTROLLER_CLASSES = {"potential_field": "PotentialField", "social_force": "SocialForce", "orca": "Orca",
                       "straight_to_goal": "StraightToGoal", "keep_course": "KeepCourse", "ground_truth": "GroundTruth"}
# The controllers with their own key in params.yaml's baselines, and the model of each (socialnav.control.params).
_CONFIGURED = {"potential_field": "PotentialFieldConfig", "social_force": "SocialForceConfig", "orca": "OrcaConfig"}
BASELINES: dict[str, MethodSpec] = {
    c: MethodSpec(c, False, controller=c, colour=_BASELINE_COLOURS[c],
                  factory=f"socialnav.control.baselines:{_CONTROLLER_CLASSES[c]}",
                  params_section=c if c in _CONFIGURED else None,
                  params_model=f"socialnav.control.params:{_CONFIGURED[c]}" if c in _CONFIGURED else None)
    for c in CONTROLLERS}


@dataclass(frozen=True)
class Comparison:
    """A comparison README's results state beside the table (``socialnav.report.summary``): what its rows compare,
    and its methods in the order shown (``"<controller>_k*"``: that controller on the learned schedule, every
    ``<controller>_k<N>`` of the run). A plugin adds one by returning it with its MethodSpecs."""

    label: str
    methods: tuple[str, ...]


COMPARISONS: list[Comparison] = [
    Comparison("the learned reward against a hand-made one, all else equal", ("irl_risk", "rl_risk")),
    Comparison("learning from the same demonstrations: MEDIRL, GAIL, AIRL, behaviour cloning",
               ("irl_risk", "gail_risk", "airl_risk", "bc_risk")),
    Comparison("the paper's method against the potential field on the same schedule, and deciding every frame",
               ("irl_risk", "potential_field_k*", "potential_field")),
    Comparison("the paper's features against ones that see the time to contact, the same MEDIRL on every "
               "demonstration and on those without contact (best goal rate kept), and the potential field on the "
               "same schedule", ("irl_risk", "irl_risk_ttc", "irl_risk_ttc_nc", "potential_field_k*")),
]
# The references every learned method's success is ordered against in README (``"_k*"``: on the learned schedule),
# and the pairs of learned methods whose order it states (socialnav.report.summary.orders).
ORDER_REFERENCES = ("potential_field", "potential_field_k*", "orca")
ORDER_PAIRS = (("irl_risk_ttc_nc", "irl_risk"),)
# Learned methods the benchmark's paired tests also compare with every other method when they ran, after
# benchmark.reference: the project's best against the baselines, beside the paper's method.
SECOND_REFERENCES = ("irl_risk_ttc_nc",)


def scheduled_name(controller: str, every: int) -> str:
    """``<controller>_k<every>``: the controller deciding every ``every`` frames."""
    return f"{controller}_k{int(every)}"


def method_spec(name: str) -> MethodSpec:
    """The spec of ``name``; ValueError naming the known methods and the scheduled pattern otherwise."""
    if name in LEARNED:
        return LEARNED[name]
    if name in BASELINES:
        return BASELINES[name]
    m = _SCHEDULED.fullmatch(str(name))
    if m and m["controller"] in SCHEDULABLE:
        base = BASELINES[m["controller"]].colour     # a darker shade of its controller's
        return MethodSpec(name, False, controller=m["controller"], decide_every=int(m["every"]),
                          colour=(int(0.6 * base[0]), int(0.6 * base[1]), int(0.6 * base[2]), 255))
    raise ValueError(f"unknown method {name!r}; expected one of {list(KNOWN)} or {SCHEDULED_FORM}")


def is_method(name: str) -> bool:
    try:
        method_spec(name)
    except ValueError:
        return False
    return True


def is_learned(name: str) -> bool:
    """A known learned method (False for baselines and unknown names)."""
    return name in LEARNED


def learned_spec(name: str) -> MethodSpec:
    """The spec of a learned method; ValueError naming the learned methods otherwise (a baseline: it is
    evaluated, not trained)."""
    spec = method_spec(name)
    if not spec.learned:
        raise ValueError(f"{name} is a baseline: it is evaluated, not trained")
    return spec


def method_colour(name: str) -> Colour:
    """A method's colour (:attr:`MethodSpec.colour`); a light grey for a name that is no method."""
    return method_spec(name).colour if is_method(name) else _GREY


def method_order(name: str) -> tuple[int, int]:
    """Sort key: registry order, a scheduled baseline right after its controller."""
    spec = method_spec(name)
    base = (spec.controller or name) if spec.decide_every else name
    return [*LEARNED, *BASELINES].index(base), spec.decide_every or 0    # the registry as it is now


# ----------------------------------------------------------------------------- methods from other packages
# A package outside this repository adds methods through this entry point group: in its pyproject.toml,
#     [project.entry-points."socialnav.methods"]
#     mine = "my_package.socialnav_methods:methods"
# where ``methods()`` returns its MethodSpecs (learned methods on a registered trainer, or with their own trainer
# class on an existing params section; baselines with their own controller class) and, if it likes, Comparisons
# for README's results. docs/architecture.md.
PLUGIN_GROUP = "socialnav.methods"
# The trainers' params sections (socialnav.config.Params): a plugin's trainer reads one of them.
TRAINER_SECTIONS = tuple(dict.fromkeys(t.section for t in TRAINERS.values()))
_PLUGIN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.]{0,63}")     # a method name: the name rule without '-'
PLUGIN_ERRORS: list[str] = []    # what went wrong loading plugins: `socialnav validate` (load_params) stops on it
PLUGINS: dict[str, str] = {}     # method -> the plugin (entry point) that registered it
PLUGIN_WHERE: dict[str, str] = {}   # method -> how an error names its plugin (entry point, value, group)


def _check_plugin_spec(spec: object) -> MethodSpec:
    """``spec`` if a plugin may register it; ValueError saying what is wrong otherwise."""
    if not isinstance(spec, MethodSpec):
        raise ValueError(f"returned {type(spec).__name__}, expected socialnav.methods.MethodSpec")
    name = spec.name
    if not isinstance(name, str) or not _PLUGIN_NAME.fullmatch(name) or ".." in name:
        raise ValueError(f"method name {name!r}: expected 1-64 letters, digits, '_', '.', no '-' or '..'")
    if name in LEARNED or name in BASELINES or _SCHEDULED.fullmatch(name):
        owner = PLUGINS.get(name)
        raise ValueError(f"method {name!r} is already registered ({'by plugin ' + owner if owner else 'built in'})")
    if spec.group not in GROUPS:
        raise ValueError(f"method {name!r}: group {spec.group!r}, expected one of {list(GROUPS)}")
    if spec.learned:
        if spec.feature_set not in FEATURE_SETS:
            raise ValueError(f"method {name!r}: feature set {spec.feature_set!r}, expected one of "
                             f"{list(FEATURE_SETS)}")
        if not isinstance(spec.trainer, TrainerSpec) or spec.trainer.section not in TRAINER_SECTIONS:
            section = getattr(spec.trainer, "section", None)
            raise ValueError(f"method {name!r}: its trainer reads params section {section!r}, which params.yaml "
                             f"does not have (a trainer reads one of {list(TRAINER_SECTIONS)})")
    elif spec.factory is None or spec.controller != name:
        raise ValueError(f"baseline {name!r}: expected controller={name!r} and a factory 'module:Class'")
    elif (spec.params_section is None) != (spec.params_model is None):
        raise ValueError(f"baseline {name!r}: give both params_section and params_model ('module:Class'), or neither")
    elif spec.params_section is not None:
        taken = {b.params_section: b.name for b in BASELINES.values() if b.params_section}
        if spec.params_section in taken or not _PLUGIN_NAME.fullmatch(spec.params_section):
            raise ValueError(f"baseline {name!r}: params_section {spec.params_section!r} "
                             + (f"is {taken[spec.params_section]}'s" if spec.params_section in taken
                                else "is no valid key"))
    return spec


def load_plugins(entry_points: Sequence | None = None) -> None:
    """Register the methods of every installed plugin (:data:`PLUGIN_GROUP`), once, at import. A plugin that fails
    to load, returns something else than MethodSpecs, or names a method already registered is skipped, and what
    went wrong is kept in :data:`PLUGIN_ERRORS`, naming the plugin (the params loader turns the first into one
    error line, so every command stops on it)."""
    if entry_points is None:
        from importlib.metadata import entry_points as installed

        entry_points = list(installed(group=PLUGIN_GROUP))
    for ep in entry_points:
        where = f"plugin {ep.name} ({ep.value}, entry point group {PLUGIN_GROUP})"
        try:
            specs = list(ep.load()())
        except Exception as e:  # noqa: BLE001 - any failure of a plugin's own code is that plugin's error
            PLUGIN_ERRORS.append(f"{where}: cannot be loaded: {type(e).__name__}: {' '.join(str(e).split())[:200]}")
            continue
        compared = [c for c in specs if isinstance(c, Comparison)]
        for spec in (s for s in specs if not isinstance(s, Comparison)):
            try:
                _check_plugin_spec(spec)
            except ValueError as e:
                PLUGIN_ERRORS.append(f"{where}: {e}")
                continue
            (LEARNED if spec.learned else BASELINES)[spec.name] = spec
            PLUGINS[spec.name] = ep.name
            PLUGIN_WHERE[spec.name] = where
        for c in compared:
            unknown = [m for m in c.methods if not (is_method(m) or (m.endswith("_k*") and m[:-3] in SCHEDULABLE))]
            if unknown:
                PLUGIN_ERRORS.append(f"{where}: comparison {c.label!r} names unknown method(s) {unknown}")
                continue
            COMPARISONS.append(c)


# Known names in the order of tables and colours: learned methods, then the baselines (a plugin's after the
# built-in ones of its kind). Set before the plugins load, so that a plugin importing this module sees it.
KNOWN: tuple[str, ...] = (*LEARNED, *BASELINES)
load_plugins()
KNOWN = (*LEARNED, *BASELINES)
