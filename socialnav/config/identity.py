"""A training run's identity: its budget, its fingerprint (what determines its results) and the params hash.

A learned method's trainer (``socialnav.methods.TrainerSpec``) names its params section and budget key; the
fingerprint is the hash of everything else the run reads, so a run is resumed only by the same configuration and
raising its budget extends it.
"""

from __future__ import annotations

import hashlib
import json
from typing import TYPE_CHECKING

from socialnav import floatpath
from socialnav.methods import LEARNED, TrainerSpec, is_learned, learned_spec

if TYPE_CHECKING:  # pragma: no cover
    from socialnav.config.params import Params


# The version of what a run folder holds (checkpoint keys, history columns): part of the fingerprint, so a run of
# an older layout is started afresh rather than resumed (2: the solver's losses are solver_*, not a2c_*; 3: the
# checkpoint's solver state is under "solver", not "a2c", and features.sets / features.scenes left the
# fingerprint: they choose what the features stage computes, not what a run reads).
RUN_LAYOUT = 3
# The features.* keys that choose which feature sets and scenes are computed: no run reads them.
FEATURES_NOT_READ = frozenset({"sets", "scenes"})
TRAIN_RUN_KEYS = ("scenes", "max_peds", "device", "num_threads", "demonstrations", "pool_sample")   # a run's train.*
# Keys added after runs were pinned, with the value that means what runs did before them: a run's identity holds
# one only when it differs, so the runs of earlier commits keep their fingerprints (and their run.json bytes).
TRAIN_RUN_KEY_DEFAULTS: dict[str, object] = {"demonstrations": "all", "pool_sample": None}
# The same for eval.* keys added later (only the params hash reads them): the hash of a default run stays.
EVAL_KEY_DEFAULTS: dict[str, object] = {"compare_crowds": ["reactive"]}
# And for benchmark.* keys added later (its report's hash).
BENCHMARK_KEY_DEFAULTS: dict[str, object] = {"budget": {}, "updates_per_iter": {}}


def trainer_of(method: str) -> TrainerSpec:
    """The trainer of a learned method (``socialnav.methods.MethodSpec.trainer``: its params section, budget key,
    factory); ValueError naming the learned methods otherwise."""
    if not is_learned(method):
        raise ValueError(f"unknown learned method {method!r}; expected one of {list(LEARNED)}")
    return learned_spec(method).trained_by()


def trainer_section(method: str) -> tuple[str, str]:
    """``(section, budget key)`` of a learned method's trainer: ``("irl", "iterations")`` for irl_* and rl_risk."""
    trainer = trainer_of(method)
    return trainer.section, trainer.budget


def iterations_of(params: Params, method: str) -> int:
    """The last iteration that `train` runs for ``method`` (irl.iterations, bc.epochs, gail.iterations, ...)."""
    section, key = trainer_section(method)
    return int(getattr(getattr(params, section), key))


def method_inputs(params: Params, method: str) -> dict:
    """The params a learned method's runs read, but its budget: the env, features (but
    :data:`FEATURES_NOT_READ`) and rl sections, the trainer's own section (irl for irl_* and rl_risk; bc, gail,
    airl for the imitation learners) without its budget key, and the train.* keys of :data:`TRAIN_RUN_KEYS`.

    What the `method_params` stage writes per method (so DVC reruns a method's train stages only when these or
    its budget change) and the body of :func:`run_fingerprint`."""
    section, budget = trainer_section(method)
    return {
        "env": params.env.model_dump(mode="json"),
        "features": params.features.model_dump(mode="json", exclude=set(FEATURES_NOT_READ)),
        section: getattr(params, section).model_dump(mode="json", exclude={budget}),
        "rl": params.rl.model_dump(mode="json"),
        "train": train_run_keys(params, method),
    }


def method_budget(params: Params, method: str) -> dict:
    """``{"<section>.<budget key>": value}``: the one key of a method's runs that :func:`method_inputs` leaves out."""
    section, budget = trainer_section(method)
    return {f"{section}.{budget}": iterations_of(params, method)}


def run_fingerprint(params: Params, method: str, seed: int) -> str:
    """Hash of everything that determines a training run's results, except its number of iterations (so a run
    can be extended): the method, the seed, the run layout and :func:`method_inputs`. ``train.num_threads`` is
    one: torch sums gradients in another order on another number of threads, so the checkpoints differ (a resume
    with another value starts afresh, never mixes)."""
    used = {"method": method, "seed": seed, "layout": RUN_LAYOUT, **method_inputs(params, method)}
    if floatpath.mode() != "portable":   # another CPU float path gives other bytes: never resume across them
        used["float_path"] = floatpath.mode()
    return hashlib.sha256(json.dumps(used, sort_keys=True).encode()).hexdigest()[:16]


def train_run_keys(params: Params, method: str | None = None) -> dict:
    """The ``train.*`` values that change a run's results (:data:`TRAIN_RUN_KEYS`), those of
    :data:`TRAIN_RUN_KEY_DEFAULTS` only when they differ from it. With a learned ``method``, its own choice of
    demonstrations (``MethodSpec.demonstrations``) stands for ``train.demonstrations``: what its runs train on."""
    keys = params.train.model_dump(mode="json", include=set(TRAIN_RUN_KEYS))
    if method is not None:
        keys["demonstrations"] = learned_spec(method).trains_on(keys["demonstrations"])
    return {k: v for k, v in keys.items() if TRAIN_RUN_KEY_DEFAULTS.get(k, object()) != v}


def params_hash(params: Params, benchmark: bool = False) -> str:
    """A short stable hash of the resolved parameters (for reports); a key of :data:`TRAIN_RUN_KEY_DEFAULTS`,
    :data:`EVAL_KEY_DEFAULTS` or :data:`BENCHMARK_KEY_DEFAULTS` at its default is left out, so the hash of a run
    of earlier commits stays what it was. The ``benchmark`` section is the benchmark report's alone
    (``benchmark=True``): the main run reads none of it, so its report's hash does not move with it."""
    values = params.model_dump(mode="json", by_alias=True)
    if not benchmark:
        del values["benchmark"]
    else:
        values["benchmark"] = {k: v for k, v in values["benchmark"].items()
                               if BENCHMARK_KEY_DEFAULTS.get(k, object()) != v}
    values["train"] = {k: v for k, v in values["train"].items() if TRAIN_RUN_KEY_DEFAULTS.get(k, object()) != v}
    values["eval"] = {k: v for k, v in values["eval"].items() if EVAL_KEY_DEFAULTS.get(k, object()) != v}
    blob = json.dumps(values, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()[:12]


def method_params_record(params: Params, method: str) -> dict:
    """What the `method_params` stage writes for ``method`` (``data/method_params/<method>.json``): the method, its
    :func:`method_inputs` and :func:`method_budget`. A train stage depends on its method's file instead of on the
    params sections of every trainer, so a ``gail.*`` change reruns gail's stages only."""
    return {"method": method, "inputs": method_inputs(params, method), "budget": method_budget(params, method)}


def first_difference(got: object, want: object, where: str = "") -> str | None:
    """The dotted key where two JSON values first differ (``""`` for the values themselves), None if equal."""
    if isinstance(got, dict) and isinstance(want, dict):
        for key in sorted(set(got) | set(want), key=str):
            if key not in got or key not in want:
                return f"{where}{key}"
            found = first_difference(got[key], want[key], f"{where}{key}.")
            if found is not None:
                return found
        return None
    return None if got == want and type(got) is type(want) else where.rstrip(".")
