"""Stage `select`: for each seed of a method, the iteration to evaluate (``socialnav.selection``).

Reads params section train (seeds, select_by: the rule of irl_* and rl_risk; bc, gail and airl have their
own, ``socialnav.selection.rules.rule``); inputs ``<runs>/seed_<k>/``: ``run.json``, every checkpoint
(the history rows come from them) and ``history.tsv`` (which must agree); a run that is incomplete, of
another method or seed, mixed or edited is refused (``socialnav.selection``). Writes ``out``
(``selected.json``, ``socialnav.artifacts.Selection``)::

    {"method": ..., "select_by": ..., "seeds": {"<k>": {"iteration": i, "svf_diff": x, "goal_rate": g,
     "checkpoint_sha256": "...", "fingerprint": "..."}}, "best_seed": k}

It names iterations, not paths: `evaluate` finds checkpoint i of seed k in the run folders it is given.
"""

from __future__ import annotations

from pathlib import Path

from socialnav.artifacts import Selection, run_folder
from socialnav.config import Params
from socialnav.errors import InputError
from socialnav.methods import LEARNED, is_learned
from socialnav.selection.rules import rule, select


def run(params: Params, method: str, runs: Path, out: Path) -> Selection:
    train = params.train
    if not is_learned(method):          # the registry as it is now (socialnav.methods.LEARNED)
        raise InputError(f"unknown learned method {method!r}; expected one of {list(LEARNED)}")
    by = rule(method, train.select_by)
    selection = select(method, {k: run_folder(runs, k) for k in train.seeds}, by)
    selection.write(out)
    chosen = ", ".join(f"seed {k}: iteration {c.iteration}" for k, c in selection.seeds.items())
    print(f"{method} ({by}): {chosen}; best seed {selection.best_seed} -> {out}")
    return selection
