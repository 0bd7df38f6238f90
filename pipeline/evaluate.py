"""Stage `evaluate`: one method on one evaluation dataset → ``episodes.parquet`` + ``metrics.json`` (+ recordings).

- ``<out>/episodes.parquet``: one row per episode and seed: ``method, seed, dataset, scene, ped_id,
  outcome, steps, horizon`` and every metric (``socialnav.eval.metrics``: success, goal_reached,
  collided, collisions, timeout, orientation_change_deg, orientation_total_deg, path_length,
  path_length_ratio, time_to_goal_s, min_ped_distance, intimate_fraction, personal_fraction,
  drift_<S>, drift_acc_<S> for each S in eval.drift_segments). ``outcome`` is one of
  success | goal_after_collision | collision | timeout (see ``socialnav.eval.metrics``).
- ``<out>/metrics.json``: ``{"method", "dataset", "n_episodes" (per seed), "n_rows", "seeds",
  "metrics": {name: {"mean", "boot_lo", "boot_hi", "seed_lo", "seed_hi", "n_seeds"}}}``; bootstrap
  over all rows; across seeds, the hierarchical bootstrap over seeds and their episodes (null with one seed).
Outputs are published together or not at all: the recordings first, then the episodes and metrics
(written beside their places before the recordings are finished), so a failure anywhere (a full
disk for the recordings, say) leaves every output as it was, and names the file that failed.

- ``<recordings>/``: when a folder is given, one Rerun recording per episode chosen by params.record
  (``all``, the default: every episode of every seed, written by a writer process while the
  evaluation goes on) and ``index.parquet`` (``socialnav.viz.writer``); the crowd is in the scene layer,
  written once per scene by ``socialnav record --scene-layer``.

Learned methods (irl_*, rl_risk) evaluate, for each seed of train.seeds, the iteration that
``selection`` (selected.json) names, loaded from ``<runs>/seed_<k>/``; baselines are
deterministic, have seed 0 only and take neither. Layouts: ``socialnav.artifacts``.
"""

from __future__ import annotations

from collections.abc import Mapping
from contextlib import ExitStack
from pathlib import Path

from socialnav.artifacts import EvalFolder, ScenesFolder, Selection
from socialnav.config import CROWDS, METHODS, Params
from socialnav.errors import InputError
from socialnav.eval.evaluate import evaluate_method, records_every_episode, select_recorded, summarize_episodes
from socialnav.io import Staged, ensure_writable_dir
from socialnav.methods import SCHEDULED_FORM, is_learned, is_method


def checkpoints(params: Params, method: str, selection: Path | None,
                runs: Path | None) -> tuple[Mapping[int, Path | None], int]:
    """``({seed: checkpoint}, recorded seed)``: train.seeds of the selection, or ``{0: None}`` for a baseline."""
    if not is_learned(method):
        if selection is not None or runs is not None:
            raise InputError(f"{method} is a baseline: it takes no --selection and no --runs")
        return {0: None}, 0
    if selection is None or runs is None:
        raise InputError(f"{method} is a learned method: give --selection (selected.json) and --runs "
                         "(the folder of its seed_<k> run folders)")
    from socialnav.selection.checked import verified_checkpoints  # torch (checkpoints): a baseline never imports it

    sel = Selection.read(selection, method)
    ck = verified_checkpoints(sel, runs, list(params.train.seeds))   # the very checkpoints select chose
    return ck, sel.best_seed if sel.best_seed in ck else params.train.seeds[0]


def run(params: Params, method: str, dataset: str, scenes: Path, out: Path, selection: Path | None = None,
        runs: Path | None = None, recordings: Path | None = None, progress: bool = True,
        crowd: str | None = None) -> dict:
    """Evaluate ``method`` on ``dataset``: write episodes.parquet and metrics.json into ``out``; return the metrics.

    ``crowd``: a comparison (stages compare_learned / compare_baseline, ``eval.compare_crowds``): the episodes
    against that crowd instead of ``eval.crowd``, outcomes and per-episode metrics only. Drift and ADE/FDE are
    left out (they replay the pedestrians whatever the crowd, so they are the main evaluation's), and so are
    recordings.
    """
    if not is_method(method):
        raise InputError(f"unknown method {method!r}; expected one of {list(METHODS)} or {SCHEDULED_FORM}")
    if crowd is not None:
        if crowd not in CROWDS:
            raise InputError(f"--crowd {crowd!r}: expected one of {list(CROWDS)}")
        if recordings is not None:
            raise InputError("--crowd evaluates a comparison, which records nothing: leave out --recordings")
        # No drift segments: evaluate_method then skips drift and, with it, the forecast (ADE/FDE).
        params = params.model_copy(update={"eval": params.eval.model_copy(update={"crowd": crowd,
                                                                                  "drift_segments": []})})
    params.eval.scenes_of(dataset)   # an unknown dataset fails here, naming the known ones
    ck, recorded_seed = checkpoints(params, method, selection, runs)
    scene_map = ScenesFolder(Path(scenes), fps=params.data.fps).load_all(params.eval.datasets[dataset])
    # Inputs good: check the outputs before the work (which also clears what dead evaluations left there).
    ensure_writable_dir(Path(out), "the evaluation")
    if recordings is not None:
        ensure_writable_dir(Path(recordings).parent, "the recordings")
        if Path(recordings).exists() and not Path(recordings).is_dir():    # it would replace a file of yours
            raise InputError(f"{recordings}: exists and is not a folder; expected the recordings folder (remove it "
                             "or pick another --recordings)")
    from socialnav import floatpath

    # The float path asked for is the one in force (socialnav.floatpath). A baseline runs numpy alone: torch,
    # whose import is most of such a short stage's time, is left out.
    learned = is_learned(method)
    floatpath.check(torch=learned)
    if learned:
        import torch

        torch.set_num_threads(params.train.num_threads)
    # All or nothing: the episodes and metrics are written beside their places, then the recordings are
    # finished and put in place, and only then the episodes and metrics; a failure anywhere publishes none.
    with Staged() as staged, ExitStack() as stack:
        # `all`: each (seed, scene)'s recordings are written in another process while its drift is computed.
        writer = None
        if recordings is not None and records_every_episode(params.record, method):
            writer = stack.enter_context(_recordings_writer(Path(recordings), scene_map, params))
        on_job = None
        if writer is not None:
            kept = params.record.seeds if is_learned(method) else None

            def on_job(traces, table):
                if kept is None or traces[0].seed in kept:       # one (seed, scene) per job
                    writer.submit(traces, table)

        episodes, traces = evaluate_method(method, dataset, scene_map, ck, env=params.env, features=params.features,
                                           baselines=params.baselines, cfg=params.eval, device=params.train.device,
                                           progress=progress, on_job=on_job)
        metrics = summarize_episodes(method, dataset, episodes, sorted(ck), params.eval)
        EvalFolder(Path(out)).stage(staged, episodes, metrics)
        if writer is not None:
            writer.finish(episodes)            # every file and the index, in the writer's folder beside its place
        elif recordings is not None:
            chosen = select_recorded(params.record, method, episodes, recorded_seed)
            _record(Path(recordings), [traces[i] for i in chosen], scene_map,
                    episodes.iloc[chosen].reset_index(drop=True), params)
        stack.close()                           # the recordings in place (the writer's folder renamed) ...
    # ... and then (leaving Staged) the episodes and metrics.
    m = metrics.metrics
    against = "" if crowd is None else f" against the {crowd} crowd"
    print(f"{method} on {dataset}{against}: {metrics.n_episodes} episodes x {len(ck)} seed(s); "
          f"success {m['success']['mean']:.3f}, collided {m['collided']['mean']:.3f}, "
          f"orientation change {m['orientation_change_deg']['mean']:.2f} deg/step")
    return metrics.to_json()


def _recordings_writer(folder: Path, scenes, params: Params):
    from socialnav.viz.writer import RecordingsWriter  # rerun: imported only when recordings are written

    return RecordingsWriter(folder, scenes, params.env, params.features)


def _record(folder: Path, traces, scenes, episodes, params: Params) -> None:
    from socialnav.viz.writer import write_recordings  # rerun: imported only when recordings are written

    write_recordings(folder, traces, scenes, episodes, params.env, params.features)
