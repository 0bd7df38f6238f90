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
    from socialnav.config import Params


# The version of what a run folder holds (checkpoint keys, history columns): part of the fingerprint, so a run of
# an older layout is started afresh rather than resumed (2: the solver's losses are solver_*, not a2c_*).
RUN_LAYOUT = 2
TRAIN_RUN_KEYS = ("scenes", "max_peds", "device", "num_threads", "demonstrations")   # the train.* keys of a run
# Keys added after runs were pinned, with the value that means what runs did before them: a run's identity holds
# one only when it differs, so the runs of earlier commits keep their fingerprints (and their run.json bytes).
TRAIN_RUN_KEY_DEFAULTS = {"demonstrations": "all"}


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


def run_fingerprint(params: Params, method: str, seed: int) -> str:
    """Hash of everything that determines a training run's results, except its number of iterations (so a run
    can be extended): the method, the seed, the env, features and rl sections, the trainer's own section (irl
    for irl_* and rl_risk; bc, gail, airl for the imitation learners) and the train.* keys of
    :data:`TRAIN_RUN_KEYS`. ``train.num_threads`` is one: torch sums gradients in another order on another
    number of threads, so the checkpoints differ (a resume with another value starts afresh, never mixes)."""
    section, budget = trainer_section(method)
    used = {
        "method": method, "seed": seed, "layout": RUN_LAYOUT,
        "env": params.env.model_dump(mode="json"), "features": params.features.model_dump(mode="json"),
        section: getattr(params, section).model_dump(mode="json", exclude={budget}),
        "rl": params.rl.model_dump(mode="json"),
        "train": train_run_keys(params),
    }
    if floatpath.mode() != "portable":   # another CPU float path gives other bytes: never resume across them
        used["float_path"] = floatpath.mode()
    return hashlib.sha256(json.dumps(used, sort_keys=True).encode()).hexdigest()[:16]


def train_run_keys(params: Params) -> dict:
    """The ``train.*`` values that change a run's results (:data:`TRAIN_RUN_KEYS`), those of
    :data:`TRAIN_RUN_KEY_DEFAULTS` only when they differ from it."""
    keys = params.train.model_dump(mode="json", include=set(TRAIN_RUN_KEYS))
    return {k: v for k, v in keys.items() if TRAIN_RUN_KEY_DEFAULTS.get(k, object()) != v}


def params_hash(params: Params) -> str:
    """A short stable hash of the resolved parameters (for reports); a key of :data:`TRAIN_RUN_KEY_DEFAULTS` at its
    default is left out, so the hash of a run of earlier commits stays what it was."""
    values = params.model_dump(mode="json", by_alias=True)
    values["train"] = {k: v for k, v in values["train"].items() if TRAIN_RUN_KEY_DEFAULTS.get(k, object()) != v}
    blob = json.dumps(values, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()[:12]
