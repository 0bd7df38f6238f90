"""Stage `train`: one learned method and seed on the training scene (MEDIRL, the RL baseline, BC, GAIL or AIRL).

Reads params sections env, features, rl, train and the method's trainer's (irl, bc, gail or airl:
``socialnav.runs.build_trainer``); inputs ``<scenes>/<s>.parquet`` and
``<features>/<feature_set>/<s>.npz`` of every training scene s (``train.scenes``, pooled
demonstrations when there are several: ``socialnav.demos.expert.training_set``); writes the run folder ``<out>/``
(``socialnav.artifacts.RunFolder``): ``checkpoints/iter_<k>.pt`` and ``history.tsv`` after every
iteration, ``run.json`` at the end (none of them holds a timing; those go to ``--timings``). A run
folder with checkpoints is resumed from its last one; it is locked while this runs.
"""

from __future__ import annotations

import time
from pathlib import Path

import torch
from tqdm import tqdm

from socialnav import floatpath
from socialnav.artifacts import RunFolder, TrainTimings, read_json
from socialnav.config import Params
from socialnav.config.identity import first_difference, method_params_record
from socialnav.errors import InputError
from socialnav.io import ensure_writable_dir, remove_stale_temps
from socialnav.runs import build_trainer, load_training_data, resolve_run, train_run


def check_method_params(params: Params, method: str, path: Path) -> None:
    """InputError naming ``path`` unless it is the `method_params` stage's file of ``method`` for ``params``: the
    train stage's DVC dependency stands for these values, so it must be their file, not a stale one."""
    got = read_json(path)
    diff = first_difference(got, method_params_record(params, method))
    if diff is not None:
        raise InputError(f"{path}: not this params file's values for {method} (they differ at {diff or 'the top'}); "
                         "rerun its stage: `dvc repro method_params` or `socialnav method-params`")


def run(params: Params, method: str, seed: int, scenes: Path, features: Path, out: Path,
        timings: Path | None = None, method_params: Path | None = None) -> dict:
    """Train ``method`` with ``seed``; returns the run summary also written to ``<out>/run.json``.

    ``method_params``: the `method_params` stage's ``<method>.json`` (what dvc.yaml's train stage depends on),
    checked against ``params`` before anything runs.

    ``timings``: a JSON file that receives the wall time of every iteration this process ran
    (added to what it already holds, so a resumed run keeps the earlier ones). Timings live
    there and nowhere in the run folder, whose bytes depend only on the parameters.
    """
    t0 = time.perf_counter()
    cfg = params.train
    if method_params is not None:
        check_method_params(params, method, Path(method_params))
    if cfg.device == "cuda" and not torch.cuda.is_available():
        raise InputError("train.device is cuda but no CUDA device is available; set train.device: cpu")
    floatpath.check()   # the float path asked for is the one in force (socialnav.floatpath)
    torch.set_num_threads(cfg.num_threads)   # the entry point is the only place that touches torch globals
    spec = resolve_run(params, method, seed)   # the run, resolved once: passed down from here
    scene, expert = load_training_data(params, spec, Path(scenes), Path(features))
    ensure_writable_dir(out, "the run folder")   # inputs good: check the output before minutes of work
    remove_stale_temps(RunFolder(Path(out)).checkpoints_dir)   # checkpoints half-written by a killed run
    if timings is not None:
        ensure_writable_dir(Path(timings).parent, "the training timings")
    trainer = build_trainer(params, spec, scene, expert)
    run_dir = RunFolder(Path(out))
    bar = tqdm(total=spec.budget + 1, desc=f"{method} seed {seed}", unit="iter")

    def progress(row: dict) -> None:
        bar.update(1)
        bar.set_postfix(svf_diff=f"{row['svf_diff']:.4f}", goal=f"{row['goal_rate']:.2f}")

    wall: dict[int, float] = {}
    try:
        with run_dir.lock():   # one writer per run folder: a second run fails at once
            _, resumed_from, summary = train_run(params, spec, None, trainer, run_dir, progress=progress,
                                                 timings=wall)
    finally:
        bar.close()
    if timings is not None:
        TrainTimings(Path(timings)).add(wall, resumed_from=resumed_from, process_s=time.perf_counter() - t0,
                                        num_threads=cfg.num_threads)
    return summary
