"""A run fit to be selected from, and the selected checkpoint evaluation reads.

Nothing damaged or mismatched is used. A run is selected from only when it is complete
and of one piece (:func:`checked_run`): its ``run.json`` is there (train writes it last) and names
this method and seed, its checkpoints are exactly iterations 0 … ``run.json``'s ``iterations``, every
one of them stores this method, seed, its own iteration and ``run.json``'s fingerprint, and
``history.tsv`` agrees with the history rows the checkpoints carry — the rows are taken from the
checkpoints. The seeds of a method must have been trained with the same params. ``selected.json``
records each chosen checkpoint's sha256 and run fingerprint, and :func:`verified_checkpoints`
(evaluate, record) refuses a checkpoint that is not the one selected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from socialnav.artifacts import RUN_REMEDY, RunFolder, RunSummary, Selection, run_folder
from socialnav.errors import InputError
from socialnav.rl.checkpoint import check_identity, read_checkpoint, verify_checkpoint

RETRAIN = RUN_REMEDY


@dataclass(frozen=True)
class CheckedRun:
    """A complete run of one method and seed: ``run.json``, the history rows and sha256 of its checkpoints."""

    summary: RunSummary
    rows: list[dict]
    digests: dict[int, str]


def run_summary(run: RunFolder, method: str, seed: int) -> RunSummary:
    """``run.json`` of a finished run of ``method`` and ``seed``; InputError naming the file otherwise."""
    return RunSummary.read(run.summary_path, method, seed)


def _same(a: object, b: object) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def checked_run(run: RunFolder, method: str, seed: int) -> CheckedRun:
    """The rows of a complete, consistent run (see the module docstring); InputError naming what is not."""
    found = run.checkpoints()
    for path in found.values():        # a damaged file is named first, whatever else is wrong
        verify_checkpoint(path)
    summary = run_summary(run, method, seed)
    want = list(range(summary.iterations + 1))
    if list(found) != want:
        have = list(found)
        shown = f"{have[:3]}...{have[-2:]}" if len(have) > 6 else str(have)
        raise InputError(f"{run.checkpoints_dir}: checkpoints of iterations {shown} ({len(have)}), but "
                         f"{run.summary_path.name} says iterations 0..{summary.iterations}: an interrupted or "
                         f"mixed run; {RETRAIN}")
    rows, digests = [], {}
    for k, path in found.items():
        ck, digests[k] = read_checkpoint(path)
        check_identity(path, ck, method=method, seed=seed, iteration=k, fingerprint=summary.fingerprint)
        rows.append(ck["row"])
    history = run.read_history()
    if len(history) != len(rows):
        raise InputError(f"{run.history_path}: {len(history)} rows, but the run has {len(rows)} checkpoints "
                         f"(edited or stale?); {RETRAIN}")
    for n, (kept, carried) in enumerate(zip(history, rows), start=2):
        bad = [c for c in carried if c in kept and not _same(float(kept[c]), float(carried[c]))]
        if bad:
            raise InputError(f"{run.history_path}:{n}: {bad[0]} {kept[bad[0]]!r} differs from the "
                             f"{carried[bad[0]]!r} that checkpoint iter_{carried['iteration']}.pt carries (edited? the "
                             f"checkpoints are what was trained); {RETRAIN}")
    return CheckedRun(summary=summary, rows=rows, digests=digests)


def verified_checkpoints(selection: Selection, runs: str | Path, seeds: list[int]) -> dict[int, Path]:
    """``{seed: checkpoint}`` of ``seeds``, each the very file ``selected.json`` chose; InputError otherwise.

    The checkpoint's sha256 must be the one recorded, its stored method, seed, iteration and fingerprint
    those of its path, ``run.json`` and the selection, and its history row the values the selection
    quotes: a replaced checkpoint, an edited ``selected.json`` or a run trained again since
    ``socialnav select`` is refused.
    """
    paths = selection.checkpoints(runs, seeds)
    for seed, path in paths.items():
        choice = selection.seeds[seed]
        run = run_folder(runs, seed)
        summary = run_summary(run, selection.method, seed)
        if summary.fingerprint != choice.fingerprint:
            raise InputError(f"{run.summary_path}: a run of another configuration (fingerprint "
                             f"{summary.fingerprint}) than selected.json chose from ({choice.fingerprint}): "
                             "trained again since `socialnav select`? rerun `socialnav select`")
        ck, digest = read_checkpoint(path)
        if digest != choice.checkpoint_sha256:
            raise InputError(f"{path}: not the checkpoint selected.json chose (sha256 {digest[:12]}…, recorded "
                             f"{choice.checkpoint_sha256[:12]}…): replaced since `socialnav select`, or selected.json "
                             "edited; rerun `socialnav select`")
        check_identity(path, ck, method=selection.method, seed=seed, iteration=choice.iteration,
                       fingerprint=choice.fingerprint)
        row = ck["row"]
        for key in ("svf_diff", "goal_rate"):
            if not _same(float(row[key]), float(getattr(choice, key))):
                raise InputError(f"selected.json of {selection.method}: seeds['{seed}'].{key} {getattr(choice, key)!r}"
                                 f" but checkpoint {path.name} carries {row[key]!r} (edited?); rerun `socialnav "
                                 "select`")
    return paths
