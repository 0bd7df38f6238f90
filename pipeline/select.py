"""Stage `select`: for each seed of a method, the checkpoint to evaluate.

``train.select_by: svf_diff`` (the default, paper Sec. V-B): the smallest SVF difference.
``goal_rate``: the highest goal rate of the greedy SVF rollout on the *training* pedestrians
(collisions end those episodes), ties to the smaller SVF difference — README "What this run
finds" measures why: the SVF difference is nearly flat between standing and walking policies.

Reads params section train (seeds, select_by); inputs ``<models>/<method>/seeds/seed_<k>/history.tsv`` (dvc.yaml's
layout) or, where that folder does not exist, ``<models>/<method>/seed_<k>/history.tsv``; writes
``<models>/<method>/selected.json`` (or ``out``):

    {"method": ..., "seeds": {"<k>": {"iteration": i, "svf_diff": x, "checkpoint": "<path>"}}, "best_seed": k}

Checkpoint paths are built from ``models`` as given (relative to the working directory when
``models`` is relative). Ties go to the earliest iteration, then the smallest seed.
"""

from __future__ import annotations

import math
from pathlib import Path

from socialnav.config import LEARNED_METHODS, Params
from socialnav.errors import InputError
from socialnav.io import write_json
from socialnav.rl.checkpoint import HISTORY_FILE, checkpoint_path, read_history


def _key(row: dict, by: str) -> tuple:
    """Sort key of a history row: smaller is better; ties go to the earliest iteration."""
    if by == "goal_rate":
        return (-row["goal_rate"], row["svf_diff"], row["iteration"])
    return (row["svf_diff"], row["iteration"])


def select_seed(run_dir: Path, by: str = "svf_diff") -> dict:
    """``{"iteration", "svf_diff", "goal_rate", "checkpoint"}`` of the best row of one run folder (``by``)."""
    rows = [r for r in read_history(run_dir / HISTORY_FILE) if not math.isnan(r["svf_diff"])]
    if not rows:
        raise InputError(f"{run_dir / HISTORY_FILE}: no iteration with an SVF difference")
    best = min(rows, key=lambda r: _key(r, by))
    ck = checkpoint_path(run_dir, best["iteration"])
    if not ck.exists():
        raise InputError(f"{ck}: checkpoint of the selected iteration is missing")
    return {"iteration": int(best["iteration"]), "svf_diff": float(best["svf_diff"]),
            "goal_rate": float(best["goal_rate"]), "checkpoint": str(ck)}


def run_dir(models: Path, method: str, seed: int) -> Path | None:
    """The run folder of one seed: ``<models>/<method>/seeds/seed_<k>`` or ``<models>/<method>/seed_<k>``."""
    for folder in (Path(models) / method / "seeds" / f"seed_{seed}", Path(models) / method / f"seed_{seed}"):
        if folder.is_dir():
            return folder
    return None


def run(params: Params, method: str, models: Path, out: Path | None = None) -> dict:
    if method not in LEARNED_METHODS:
        raise InputError(f"unknown learned method {method!r}; expected one of {list(LEARNED_METHODS)}")
    method_dir = Path(models) / method
    seeds = list(params.train.seeds)
    folders = {k: run_dir(models, method, k) for k in seeds}
    missing = [str(method_dir / "seeds" / f"seed_{k}") for k, f in folders.items() if f is None]
    if missing:
        raise InputError(f"missing training run folder(s) for {method}: {missing} (or {method_dir}/seed_<k>; "
                         "run `socialnav train`)")
    by = params.train.select_by
    chosen = {str(k): select_seed(folders[k], by) for k in seeds}
    best_seed = min(seeds, key=lambda k: (*_key({**chosen[str(k)], "iteration": 0}, by), k))
    result = {"method": method, "select_by": by, "seeds": chosen, "best_seed": best_seed}
    write_json(method_dir / "selected.json" if out is None else Path(out), result)
    return result
