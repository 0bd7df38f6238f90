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

import re
from dataclasses import dataclass

FEATURE_SETS = ("risk", "risk_ext", "sam_gc", "vasquez_f1_gc", "vasquez_f3_gc")
CONTROLLERS = ("potential_field", "social_force", "orca", "straight_to_goal", "keep_course", "ground_truth")
# The velocity controllers (they act through the action adapter), which can also decide on a schedule.
SCHEDULABLE = ("potential_field", "social_force", "orca", "straight_to_goal")
SCHEDULED_FORM = (f"<controller>_k<N> (a decision every N frames, 1 <= N <= 999; a controller of "
                  f"{list(SCHEDULABLE)})")
_SCHEDULED = re.compile(r"(?P<controller>[a-z_]+)_k(?P<every>[1-9][0-9]{0,2})")


@dataclass(frozen=True)
class MethodSpec:
    """What a method is: how it is trained (if at all) and how it decides.

    Attributes:
        name: the name in params.yaml.
        learned: trained by the `train` stage (per seed) and evaluated from a checkpoint.
        feature_set: the feature set a learned policy reads (None for baselines).
        trainer: ``medirl`` (a learned reward, docs/method.md §4), ``rl`` (the hand-made reward), ``bc``, ``gail``
            or ``airl`` (``socialnav.il``); None for baselines.
        controller: the hand-made controller of a baseline (None for learned methods).
        decide_every: frames per decision of a scheduled baseline (None: it decides every frame; a learned
            policy decides every ``env.control_every`` frames).
        select_by: the method's own checkpoint-selection rule (``socialnav.irl.selection``), None: ``train.select_by``.
            bc: the lowest held-out loss (behaviour cloning's early stopping); gail, airl: the highest training
            goal rate (their papers keep the final policy; adversarial training is not monotone, so the last
            iteration is a draw of the oscillation, and the goal rate is this project's alternative rule).
    """

    name: str
    learned: bool
    feature_set: str | None = None
    trainer: str | None = None
    controller: str | None = None
    decide_every: int | None = None
    select_by: str | None = None

    @property
    def learns_reward(self) -> bool:
        """Its checkpoints carry a learned reward net (recorded in the recordings): MEDIRL's R, AIRL's g."""
        return self.trainer in ("medirl", "airl")


LEARNED: dict[str, MethodSpec] = {
    **{f"irl_{fs}": MethodSpec(f"irl_{fs}", True, feature_set=fs, trainer="medirl") for fs in FEATURE_SETS},
    "rl_risk": MethodSpec("rl_risk", True, feature_set="risk", trainer="rl"),
    **{f"bc_{fs}": MethodSpec(f"bc_{fs}", True, feature_set=fs, trainer="bc", select_by="bc_val_loss")
       for fs in ("risk", "risk_ext")},
    "gail_risk": MethodSpec("gail_risk", True, feature_set="risk", trainer="gail", select_by="goal_rate"),
    "airl_risk": MethodSpec("airl_risk", True, feature_set="risk", trainer="airl", select_by="goal_rate"),
}
BASELINES: dict[str, MethodSpec] = {c: MethodSpec(c, False, controller=c) for c in CONTROLLERS}
# Known names in the order of tables and colours: learned methods, then the baselines.
KNOWN = (*LEARNED, *BASELINES)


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
        return MethodSpec(name, False, controller=m["controller"], decide_every=int(m["every"]))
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


def method_order(name: str) -> tuple[int, int]:
    """Sort key: registry order, a scheduled baseline right after its controller."""
    spec = method_spec(name)
    base = spec.controller if spec.decide_every else name
    return KNOWN.index(base), spec.decide_every or 0
