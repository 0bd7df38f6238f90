"""Checkpoint selection: for each seed of a method, the iteration to evaluate (paper Sec. V-B).

``by = "svf_diff"`` (the default): the smallest SVF difference. ``"goal_rate"``: the highest
goal rate of the greedy SVF rollout on the *training* pedestrians (collisions end those
episodes), ties to the smaller SVF difference — docs/results.md ("What the default run finds") measures why: the
SVF difference is nearly flat between standing and walking policies. Ties go to the earliest
iteration; the best seed is the best of the seeds' choices, ties to the smallest seed.
"""

from __future__ import annotations

import math

from socialnav.artifacts import RunFolder, SeedChoice, Selection
from socialnav.errors import InputError


def _key(row: dict, by: str) -> tuple:
    """Sort key of a history row: smaller is better; ties go to the earliest iteration."""
    if by == "goal_rate":
        return (-row["goal_rate"], row["svf_diff"], row["iteration"])
    return (row["svf_diff"], row["iteration"])


def best_row(rows: list[dict], by: str) -> dict:
    """The best history row by ``by`` among those with an SVF difference; ValueError if there is none."""
    rows = [r for r in rows if not math.isnan(r["svf_diff"])]
    if not rows:
        raise ValueError("no iteration with an SVF difference")
    return min(rows, key=lambda r: _key(r, by))


def choose(run: RunFolder, by: str) -> SeedChoice:
    """The iteration kept from one run folder; InputError if its history is empty or its checkpoint missing."""
    try:
        row = best_row(run.read_history(), by)
    except ValueError as e:
        raise InputError(f"{run.history_path}: {e}") from None
    run.existing_checkpoint(row["iteration"])
    return SeedChoice(iteration=int(row["iteration"]), svf_diff=float(row["svf_diff"]),
                      goal_rate=float(row["goal_rate"]))


def select(method: str, runs: dict[int, RunFolder], by: str) -> Selection:
    """The :class:`~socialnav.artifacts.Selection` of ``method`` from its run folders ``{seed: run}``."""
    missing = [str(r.path) for r in runs.values() if not r.path.is_dir()]
    if missing:
        raise InputError(f"missing training run folder(s) for {method}: {missing} (run `socialnav train`)")
    chosen = {seed: choose(run, by) for seed, run in runs.items()}
    best = min(chosen, key=lambda k: (*_key({**vars(chosen[k]), "iteration": 0}, by), k))
    return Selection(method=method, select_by=by, seeds=chosen, best_seed=best)
