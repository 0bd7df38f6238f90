"""Checkpoint selection: for each seed of a method, the iteration to evaluate (paper Sec. V-B).

``by = "svf_diff"`` (the default): the smallest SVF difference. ``"goal_rate"``: the highest
goal rate of the greedy SVF rollout on the *training* pedestrians (collisions end those
episodes), ties to the smaller SVF difference — docs/results.md ("What the default run finds") measures why: the
SVF difference is nearly flat between standing and walking policies. ``"bc_val_loss"``: the lowest
held-out cross-entropy of behaviour cloning (its own early-stopping rule, ``socialnav.il.bc``). Ties go
to the earliest iteration; the best seed is the best of the seeds' choices, ties to the smallest seed.

Which rule a method uses is :func:`rule`: the method's own (``MethodSpec.select_by``: bc, gail, airl)
or else ``train.select_by`` (irl_*, rl_risk).
"""

from __future__ import annotations

from socialnav.artifacts import RunFolder, RunSummary, SeedChoice, Selection, read_json
from socialnav.errors import InputError
from socialnav.methods import SELECTION_RULES, SelectionRule, method_spec
from socialnav.selection.checked import RETRAIN, checked_run


def rule(method: str, default: str) -> str:
    """The name of ``method``'s selection rule: its registry rule (``MethodSpec.select_by``) or ``default``
    (``train.select_by``)."""
    return method_spec(method).rule(default).name


def _rule(by: str | SelectionRule) -> SelectionRule:
    if isinstance(by, SelectionRule):
        return by
    if by not in SELECTION_RULES:
        raise ValueError(f"unknown selection rule {by!r}; expected one of {list(SELECTION_RULES)}")
    return SELECTION_RULES[by]


def best_row(rows: list[dict], by: str | SelectionRule) -> dict:
    """The best history row by the rule ``by`` (``socialnav.methods.SelectionRule``, or its name) among those
    with an SVF difference; ValueError if there is none."""
    return _rule(by)(rows)


def choose(run: RunFolder, by: str, method: str | None = None, seed: int | None = None) -> SeedChoice:
    """The iteration kept from one complete run (rows from its checkpoints); ``method`` and ``seed``
    default to what its ``run.json`` says."""
    return _choose(run, by, method, seed)[0]


def _choose(run: RunFolder, by: str, method: str | None, seed: int | None) -> tuple[SeedChoice, RunSummary]:
    if method is None or seed is None:
        summary = read_json(run.summary_path) if run.summary_path.is_file() else {}
        method = summary.get("method") if method is None else method
        seed = summary.get("seed") if seed is None else seed
    if not isinstance(method, str) or not isinstance(seed, int):   # no run.json, or one that names neither
        if not run.summary_path.is_file():
            raise InputError(f"{run.summary_path}: not found: the training run did not finish (interrupted?); "
                             f"{RETRAIN}")
        raise InputError(f"{run.summary_path}: expected keys 'method' (a string) and 'seed' (an integer); {RETRAIN}")
    checked = checked_run(run, method, seed)
    try:
        row = best_row(checked.rows, by)
    except ValueError as e:
        raise InputError(f"{run.path}: {e}") from None
    k = int(row["iteration"])
    return SeedChoice(iteration=k, svf_diff=float(row["svf_diff"]), goal_rate=float(row["goal_rate"]),
                      checkpoint_sha256=checked.digests[k], fingerprint=checked.summary.fingerprint), checked.summary


def select(method: str, runs: dict[int, RunFolder], by: str) -> Selection:
    """The :class:`~socialnav.artifacts.Selection` of ``method`` from its run folders ``{seed: run}``."""
    missing = [str(r.path) for r in runs.values() if not r.path.is_dir()]
    if missing:
        raise InputError(f"missing training run folder(s) for {method}: {missing} (run `socialnav train`)")
    chosen, summaries = {}, {}
    for seed, run in runs.items():
        chosen[seed], summaries[seed] = _choose(run, by, method, seed)
    first = next(iter(runs))
    for seed, summary in summaries.items():      # one configuration for every seed (a t interval across them)
        diff = [k for k in sorted(set(summary.params) | set(summaries[first].params))
                if summary.params.get(k) != summaries[first].params.get(k)]
        if diff:
            raise InputError(f"{runs[seed].summary_path}: trained with other params.{diff[0]} than seed {first} "
                             f"({runs[first].summary_path}): a mixed method; rerun `socialnav train` for the stale "
                             "seeds")
    # The best seed by the rule's `across` (bc: its seeds hold out different pedestrians, so their held-out losses
    # do not compare: by goal rate).
    chooser = _rule(by)
    across = _rule(chooser.across or chooser.name)
    best = min(chosen, key=lambda k: (*across.key({"svf_diff": chosen[k].svf_diff, "goal_rate": chosen[k].goal_rate,
                                                   "iteration": 0}), k))
    return Selection(method=method, select_by=by, seeds=chosen, best_seed=best)
