"""The training layer: what every trainer shares and the loop that checkpoints and resumes one.

It sits below the trainers (``socialnav.irl.medirl``: MEDIRL and the RL baseline; ``socialnav.il``: behaviour
cloning, GAIL, AIRL) and above what they train with (env, features, the SVF of ``socialnav.demos.svf``, the
policy solvers of ``socialnav.rl``), so no trainer imports another and nothing here imports a trainer:

- :class:`Trainer`: the protocol :func:`train` drives (a registry entry's ``TrainerSpec.factory`` builds one);
- :class:`TrainerBase`: its common members (the expert check, the policy, ``dims``, ``hidden``, ``stopped``)
  and the checkpoint skeleton (``iteration``, ``policy``, ``reward``, the trainer's own state, ``rng``);
- :func:`greedy_rollout`, :func:`outcome_row`, :func:`return_per_episode`: the greedy rollout every history
  row is measured on and the columns every trainer writes (``socialnav.artifacts.HISTORY_COLUMNS``);
- :class:`Diverged` and :func:`check_finite`: no NaN model is ever written;
- :func:`train`: iterations 0 … budget with a checkpoint and a history row after each, resumable.

They live in ``protocol`` (the protocol, the base class, the divergence checks), ``rows`` (the history columns)
and ``loop`` (:func:`train`); this package is the surface a trainer, in the repository or in a plugin, imports.
"""

from socialnav.training.loop import train
from socialnav.training.protocol import (
    POLICY_KEYS,
    Diverged,
    Trainer,
    TrainerBase,
    check_expert,
    check_finite,
    hint,
    load_solver_state,
    solver_state,
    suspect,
)
from socialnav.training.rows import greedy_rollout, outcome_row, return_per_episode

__all__ = ["POLICY_KEYS", "Diverged", "Trainer", "TrainerBase", "check_expert", "check_finite", "greedy_rollout",
           "hint", "load_solver_state", "outcome_row", "return_per_episode", "solver_state", "suspect", "train"]
