"""Stage `train`: one learned method and seed on the training scene (deterministic MEDIRL or the RL baseline).

Reads params sections env, features, irl, rl, train; inputs ``<scenes>/<s>.parquet`` and
``<features>/<feature_set>/<s>.npz`` of every training scene s (``train.scenes``, pooled
demonstrations when there are several: ``socialnav.irl.expert.training_set``); writes the run folder ``<out>/``
(``socialnav.artifacts.RunFolder``): ``checkpoints/iter_<k>.pt`` and ``history.tsv`` after every
iteration, ``run.json`` at the end (none of them holds a timing; those go to ``--timings``). A run
folder with checkpoints is resumed from its last one; it is locked while this runs.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from socialnav.artifacts import FeaturesFolder, RunFolder, ScenesFolder, TrainTimings
from socialnav.config import TRAIN_RUN_KEYS, Params, feature_set_of, run_fingerprint
from socialnav.env.replay import EnvParams, decision_horizons, horizons
from socialnav.errors import InputError
from socialnav.features.core import make_feature_set
from socialnav.io import ensure_writable_dir, remove_stale_temps
from socialnav.irl.expert import load_expert, training_set
from socialnav.irl.medirl import Medirl, train
from socialnav.methods import method_spec


def run(params: Params, method: str, seed: int, scenes: Path, features: Path, out: Path,
        timings: Path | None = None) -> dict:
    """Train ``method`` with ``seed``; returns the run summary also written to ``<out>/run.json``.

    ``timings``: a JSON file that receives the wall time of every iteration this process ran
    (added to what it already holds, so a resumed run keeps the earlier ones). Timings live
    there and nowhere in the run folder, whose bytes depend only on the parameters.
    """
    t0 = time.perf_counter()
    try:
        fs_name = feature_set_of(method)
    except ValueError as e:
        raise InputError(str(e)) from None
    cfg = params.train
    if cfg.device == "cuda" and not torch.cuda.is_available():
        raise InputError("train.device is cuda but no CUDA device is available; set train.device: cpu")
    torch.set_num_threads(cfg.num_threads)   # the entry point is the only place that touches torch globals

    scene_folder, feature_folder = ScenesFolder(Path(scenes), fps=params.data.fps), FeaturesFolder(Path(features))
    parts, experts = [], []
    for name in cfg.scenes:   # each scene's demonstrations checked against it, then pooled
        scene = scene_folder.load(name)
        expert_path = feature_folder.expert(fs_name, name)
        expert = load_expert(expert_path).first(cfg.max_peds)
        if expert.scene != name:
            raise InputError(f"{expert_path}: expert of scene {expert.scene!r}, expected {name!r}")
        if expert.scene_sha256 is None:
            raise InputError(f"{expert_path}: records no sha256 of the scene it was computed from (written by an "
                             "older socialnav? rerun `socialnav features`)")
        if expert.scene_sha256 != scene_folder.sha256(name):
            raise InputError(f"{expert_path}: computed from another {scene_folder.parquet(name)} (sha256 differs; "
                             "stale features? rerun `socialnav features`)")
        env_params = EnvParams.from_config(params.env, scene.fps)
        if expert.cols.max() >= scene.n_peds or not np.array_equal(
                expert.trajectories.horizon,
                decision_horizons(horizons(scene, expert.cols, env_params.horizon_factor), env_params.control_every)):
            raise InputError(f"{expert_path}: does not match {scene_folder.parquet(name)}, env.horizon_factor and "
                             "env.control_every (stale features? rerun `socialnav features`)")
        parts.append(scene)
        experts.append(expert)
    scene, expert = training_set(parts, experts, params.env.horizon_factor)
    ensure_writable_dir(out, "the run folder")   # inputs good: check the output before minutes of work
    remove_stale_temps(RunFolder(Path(out)).checkpoints_dir)   # checkpoints half-written by a killed run
    if timings is not None:
        ensure_writable_dir(Path(timings).parent, "the training timings")
    env_params = EnvParams.from_config(params.env, scene.fps)
    feature_set = make_feature_set(fs_name, params.features, env_params)

    rng = np.random.default_rng(seed)
    generator = torch.Generator().manual_seed(seed)
    trainer = Medirl(scene, expert, env_params, feature_set, params.irl, params.rl,
                     learn_reward=method_spec(method).learns_reward, rng=rng, generator=generator, device=cfg.device)

    run_dir = RunFolder(Path(out))
    bar = tqdm(total=params.irl.iterations + 1, desc=f"{method} seed {seed}", unit="iter")

    def progress(row: dict) -> None:
        bar.update(1)
        bar.set_postfix(svf_diff=f"{row['svf_diff']:.4f}", goal=f"{row['goal_rate']:.2f}")

    wall: dict[int, float] = {}
    try:
        with run_dir.lock():   # one writer per run folder: a second run fails at once
            # run.json says the run is complete (select refuses a run without it): gone until the end.
            run_dir.summary_path.unlink(missing_ok=True)
            rows, resumed_from = train(trainer, params.irl.iterations, run_dir, method=method, seed=seed,
                                       fingerprint=run_fingerprint(params, method, seed), progress=progress,
                                       timings=wall)
            best = min(rows, key=lambda r: (r["svf_diff"], r["iteration"]))
            # Only what the run computed: identical runs (and a resumed one) write identical bytes.
            summary = {
                "method": method, "seed": seed, "feature_set": fs_name, "scenes": list(cfg.scenes),
                "dims": trainer.dims, "hidden": trainer.hidden, "n_pedestrians": int(expert.cols.size),
                "iterations": len(rows) - 1,
                "best": {"iteration": best["iteration"], "svf_diff": best["svf_diff"],
                         "checkpoint": str(run_dir.checkpoint(best["iteration"]).relative_to(run_dir.path))},
                "params": {
                    "env": params.env.model_dump(mode="json"), "features": params.features.model_dump(mode="json"),
                    "irl": params.irl.model_dump(mode="json"), "rl": params.rl.model_dump(mode="json"),
                    "train": params.train.model_dump(mode="json", include=set(TRAIN_RUN_KEYS)),
                },
                "fingerprint": run_fingerprint(params, method, seed),
            }
            run_dir.write_summary(summary)
    finally:
        bar.close()
    if timings is not None:
        TrainTimings(Path(timings)).add(wall, resumed_from=resumed_from, process_s=time.perf_counter() - t0,
                                        num_threads=cfg.num_threads)
    return summary
