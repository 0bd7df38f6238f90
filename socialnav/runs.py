"""A training run from the params: the one place that turns a method name into a trainer and runs it.

The `train` stage, ``socialnav ablate``, ``socialnav bench`` and the Gymnasium reward loader build runs
through here, so a method means the same run wherever it is trained:

- :func:`load_training_data`: the training scenes and their demonstrations (the expert features the
  `features` stage wrote), each checked against its scene, pooled (``train.scenes``);
- :func:`build_trainer`: the trainer of a method (``socialnav.methods``: its feature set, whether it
  learns a reward; the policy solver is ``rl.solver``), seeded;
- :func:`train_run`: iterations with a checkpoint and a history row after each, resumable, into a
  run folder (``socialnav.artifacts.RunFolder``), then its ``run.json``.

A trainer (:class:`socialnav.training.Trainer`) is what :func:`socialnav.training.train` drives; the registry
entry of a method names its class (``socialnav.methods.TrainerSpec.factory``: MEDIRL and the RL baseline are
:class:`socialnav.irl.medirl.Medirl`, the imitation learners :class:`socialnav.il.bc.BehaviourCloning`,
:class:`socialnav.il.adversarial.Gail` and :class:`socialnav.il.adversarial.Airl`), its params section and its
budget key (``irl.iterations``, ``bc.epochs``, ``gail.iterations``, ``airl.iterations``), so this module names
no trainer.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from socialnav.artifacts import FeaturesFolder, RunFolder, RunSummary, ScenesFolder
from socialnav.config import Params, Section, run_fingerprint, train_run_keys
from socialnav.data.scene import Scene
from socialnav.demos.expert import ExpertData, load_expert, training_set
from socialnav.env.replay import EnvParams, decision_horizons, ground_truth_contacts, horizons
from socialnav.errors import InputError
from socialnav.features.core import make_feature_set
from socialnav.methods import MethodSpec, TrainerSpec, learned_spec
from socialnav.training import Trainer, train


def learned_spec_of(method: str) -> MethodSpec:
    """The registry spec of a learned method; InputError naming the learned methods (or saying it is a
    baseline) otherwise."""
    try:
        return learned_spec(method)
    except ValueError as e:
        raise InputError(str(e)) from None


def feature_set_name(method: str) -> str:
    """The feature set a learned method reads; InputError naming the learned methods otherwise."""
    return learned_spec_of(method).policy_features()


@dataclass(frozen=True)
class RunSpec:
    """One training run resolved once from the params (:func:`resolve_run`), for the stage to pass down.

    Attributes:
        method, seed: what is trained; ``spec`` its registry entry (``trainer``: its TrainerSpec).
        feature_set: the feature set its policy reads.
        section: the trainer's params section (``params.irl``, ``params.bc``, ...).
        budget: the last iteration `train` runs (``<section>.<TrainerSpec.budget>``).
        fingerprint: :func:`~socialnav.config.run_fingerprint` of the run (each checkpoint stores it).
    """

    method: str
    seed: int
    spec: MethodSpec
    trainer: TrainerSpec
    feature_set: str
    section: Section
    budget: int
    fingerprint: str


def resolve_run(params: Params, method: str, seed: int) -> RunSpec:
    """The :class:`RunSpec` of ``method`` and ``seed`` under ``params``; InputError for a name that is no learned
    method."""
    spec = learned_spec_of(method)
    trainer = spec.trained_by()
    section = getattr(params, trainer.section)
    return RunSpec(method=method, seed=seed, spec=spec, trainer=trainer, feature_set=spec.policy_features(),
                   section=section, budget=int(getattr(section, trainer.budget)),
                   fingerprint=run_fingerprint(params, method, seed))


def _resolved(params: Params, method: str | RunSpec, seed: int | None) -> RunSpec:
    if isinstance(method, RunSpec):
        if seed is not None and seed != method.seed:
            raise ValueError(f"seed {seed} given with the run of seed {method.seed}")
        return method
    if seed is None:
        raise ValueError("a method name needs its seed")
    return resolve_run(params, method, seed)


def load_training_data(params: Params, method: str | RunSpec, scenes: Path, features: Path) -> tuple[Scene, ExpertData]:
    """The training scene (``train.scenes`` pooled) and its demonstrations in ``method``'s feature set (a method
    name, or its :class:`RunSpec`).

    Each scene's expert file must be of that scene (same parquet, by sha256), of ``env.horizon_factor``
    and ``env.control_every``: stale features are refused with the command that renews them.
    """
    fs_name = method.feature_set if isinstance(method, RunSpec) else feature_set_name(method)
    cfg = params.train
    scene_folder, feature_folder = ScenesFolder(Path(scenes), fps=params.data.fps), FeaturesFolder(Path(features))
    parts, experts = [], []
    for name in cfg.scenes:
        scene = scene_folder.load(name)
        expert_path = feature_folder.expert(fs_name, name)
        expert = load_expert(expert_path).first(cfg.max_peds)
        if expert.scene != name:
            raise InputError(f"{expert_path}: expert of scene {expert.scene!r}, expected {name!r}")
        if expert.scene_sha256 is None:
            raise InputError(f"{expert_path}: records no sha256 of the scene it was computed from (written by an "
                             "older socialnav? rerun `socialnav features`)")
        if expert.scene_sha256 != scene_folder.sha256(name):
            raise InputError(f"{expert_path}: computed from another {scene_folder.parquet(name)} (sha256 differs; "
                             "stale features? rerun `socialnav features`)")
        env = EnvParams.from_config(params.env, scene.fps)
        if expert.cols.max() >= scene.n_peds or not np.array_equal(
                expert.trajectories.horizon,
                decision_horizons(horizons(scene, expert.cols, env.horizon_factor), env.control_every)):
            raise InputError(f"{expert_path}: does not match {scene_folder.parquet(name)}, env.horizon_factor and "
                             "env.control_every (stale features? rerun `socialnav features`)")
        parts.append(scene)
        experts.append(expert)
    return chosen_demonstrations(params, method.method if isinstance(method, RunSpec) else method, parts, experts)


def chosen_demonstrations(params: Params, method: str, scenes: list[Scene],
                          experts: list[ExpertData]) -> tuple[Scene, ExpertData]:
    """The training scene (``scenes`` pooled) and the demonstrations that ``method`` trains on among ``experts``
    (one per scene): its own choice (``MethodSpec.demonstrations``) or ``train.demonstrations``'s; all, or
    :func:`without_contacts`. The `train` stage and ``socialnav ablate`` both come through here."""
    scene, expert = training_set(scenes, experts, params.env.horizon_factor)
    if learned_spec_of(method).trains_on(params.train.demonstrations) == "no_contact":
        expert = without_contacts(scene, expert, EnvParams.from_config(params.env, scene.fps))
    return scene, expert


def without_contacts(scene: Scene, expert: ExpertData, env: EnvParams) -> ExpertData:
    """The demonstrations whose own motion touches no other disc (``train.demonstrations: no_contact``; the
    ground truth's collisions, :func:`~socialnav.env.replay.ground_truth_contacts`); says on stderr how many it
    kept. InputError when none is left."""
    touched = ground_truth_contacts(scene, expert.cols, env)
    if touched.all():
        raise InputError(f"train.demonstrations: no_contact leaves no demonstration of {scene.name} (all "
                         f"{touched.size} touch another disc); use all")
    print(f"train.demonstrations no_contact: {int((~touched).sum())} of {touched.size} demonstrations of "
          f"{scene.name} kept ({int(touched.sum())} touch another disc)", file=sys.stderr)
    return expert.only(~touched)


def build_trainer(params: Params, method: str | RunSpec, scene: Scene, expert: ExpertData,
                  seed: int | None = None) -> Trainer:
    """The trainer of ``method`` (a name and ``seed``, or its :class:`RunSpec`) on ``scene`` and ``expert``: the class
    its registry entry names (``TrainerSpec.factory``) with its params section, its randomness from the seed only."""
    run = _resolved(params, method, seed)
    trainer, fs_name, seed = run.trainer, run.feature_set, run.seed
    env = EnvParams.from_config(params.env, scene.fps)
    features = make_feature_set(fs_name, params.features, env)
    seeded = dict(rng=np.random.default_rng(seed), generator=torch.Generator().manual_seed(seed),
                  device=params.train.device)
    if params.train.pool_sample is not None:   # only then: a trainer that cannot sample its pool needs no keyword
        seeded["pool_sample"] = params.train.pool_sample
    return trainer.load()(scene, expert, env, features, run.section, params.rl, **seeded, **dict(trainer.options))


def train_run(params: Params, method: str | RunSpec, seed: int | None, trainer: Trainer, run: RunFolder, *,
              progress: Callable[[dict], None] | None = None,
              timings: dict[int, float] | None = None) -> tuple[list[dict], int | None, dict]:
    """Train (or resume) ``run`` to the method's budget (``RunSpec.budget``) and write its ``run.json``; ``method``
    is a name and ``seed``, or its :class:`RunSpec` (``seed`` None).

    Returns the history rows, the iteration resumed from (None: a fresh run) and the summary
    (``run.json``: only what the run computed, so identical runs write identical bytes). The
    caller holds the run folder's lock.
    """
    spec = _resolved(params, method, seed)
    method, seed, fp = spec.method, spec.seed, spec.fingerprint
    run.summary_path.unlink(missing_ok=True)   # run.json says the run is complete (select refuses one without it)
    rows, resumed_from = train(trainer, spec.budget, run, method=method, seed=seed, fingerprint=fp,
                               progress=progress, timings=timings)
    section = spec.trainer.section
    # Which iteration is kept is the `select` stage's business (train.select_by, selected.json), not the run's.
    summary = RunSummary(
        method=method, seed=seed, feature_set=trainer.features.name, scenes=list(params.train.scenes),
        dims=trainer.dims, hidden=trainer.hidden, n_pedestrians=int(trainer.expert.cols.size),
        iterations=len(rows) - 1,
        params={
            "env": params.env.model_dump(mode="json"), "features": params.features.model_dump(mode="json"),
            section: spec.section.model_dump(mode="json"), "rl": params.rl.model_dump(mode="json"),
            "train": train_run_keys(params, method),
        },
        fingerprint=fp,
    )
    run.write_summary(summary)
    return rows, resumed_from, summary.to_json()
