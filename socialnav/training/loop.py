"""The training loop: iterations 0 … budget with a checkpoint and a history row after each, resumable bit for bit."""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable

from socialnav.artifacts import RunFolder
from socialnav.errors import InputError
from socialnav.rl.checkpoint import FORMAT, CheckpointFormatError, load_checkpoint, save_checkpoint, verify_checkpoint
from socialnav.training.protocol import Trainer


def train(trainer: Trainer, iterations: int, run: RunFolder, *, method: str, seed: int, fingerprint: str,
          progress: Callable[[dict], None] | None = None,
          timings: dict[int, float] | None = None) -> tuple[list[dict], int | None]:
    """Run iterations 0 … ``iterations`` writing a checkpoint and ``history.tsv`` into the run folder after each.

    If ``run`` already has checkpoints, the run continues from the last one (its history rows
    after it are dropped) and ends with the same results as an uninterrupted run. A trainer that is
    ``stopped`` (early stopping) ends the run before ``iterations``. Checkpoints
    of a different configuration (``fingerprint``: everything that determines the results
    except the number of iterations, so raising it extends a run) are deleted with a warning
    and the run starts afresh. ``progress(row)`` is called
    after every iteration (also for the rows restored on resume). Returns the rows of
    iterations 0 … max(iterations, last) and the iteration resumed from (None: fresh run).
    ``timings`` (when given) receives the wall time of every iteration run by this call, s: rows
    and checkpoints hold no timings, so identical runs (and a resumed run) write identical bytes.
    """
    out = run.path
    found = run.checkpoints()
    rows: list[dict] = []
    resumed_from = None
    if found:
        for path in found.values():      # every one, not only the last: select and evaluate read them
            verify_checkpoint(path)
        try:
            ck = load_checkpoint(found[max(found)])
            stale = None
            if ck.get("fingerprint") != fingerprint or ck.get("method") != method or ck.get("seed") != seed:
                stale = f"a different run configuration (method {ck.get('method')}, seed {ck.get('seed')})"
        except CheckpointFormatError:
            stale = f"an older checkpoint format (this code writes format {FORMAT})"
        if stale is not None:
            # Stale checkpoints of another configuration or format (dvc.yaml persists the checkpoints folder
            # across parameter and code changes): they cannot be continued, so the run starts afresh.
            warnings.warn(f"{out}: checkpoints of {stale} are discarded; training starts from iteration 0",
                          stacklevel=2)
            for path in found.values():
                path.unlink()
            found = {}
    if found:
        resumed_from = max(found)
        trainer.load_state_dict(ck)
        old = run.read_history() if run.history_path.exists() else []
        rows = [r for r in old if r["iteration"] <= resumed_from]
        if [r["iteration"] for r in rows] != list(range(resumed_from + 1)):
            # History lost or out of step with the checkpoints: every checkpoint carries its row.
            missing = [k for k in range(resumed_from + 1) if k not in found]
            if missing:
                raise InputError(f"{out}: history.tsv is incomplete and checkpoint(s) {missing} are missing")
            rows = [load_checkpoint(found[k])["row"] for k in range(resumed_from + 1)]
        run.write_history(rows)
        if progress is not None:
            for r in rows:
                progress(r)
    while trainer.iteration < iterations and not trainer.stopped:
        start = time.perf_counter()
        row = trainer.run_iteration()
        if timings is not None:
            timings[row["iteration"]] = time.perf_counter() - start
        checkpoint = {
            "format": FORMAT, "method": method, "seed": seed, "feature_set": trainer.features.name,
            "dims": trainer.dims, "hidden": trainer.hidden, "fingerprint": fingerprint, "row": row,
            **trainer.state_dict(),
        }
        save_checkpoint(run.checkpoint(row["iteration"]), checkpoint)
        rows.append(row)
        run.write_history(rows)
        if progress is not None:
            progress(row)
    return rows, resumed_from
