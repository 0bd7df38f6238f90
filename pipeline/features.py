"""Stage `features`: expert feature trajectories and expert SVF per scene.

For one feature set and every scene in ``features.scenes``: each pedestrian's ground-truth
episode (the environment's ``ground_truth`` mode, heading = direction of motion) run through
the feature extractor, counted with absorbing terminal padding to H_p (docs/method.md §4), saved
as ``<out>/<scene>.npz`` (format: socialnav/demos/expert.py). Each file is written atomically.
"""

from __future__ import annotations

import time
from pathlib import Path

from tqdm import tqdm

from socialnav.artifacts import FeatureSetFolder, ScenesFolder
from socialnav.config import Params
from socialnav.demos.expert import expert_demonstrations, save_expert
from socialnav.errors import InputError
from socialnav.io import ensure_writable_dir, write_json
from socialnav.methods import FEATURE_SETS


def run(params: Params, feature_set: str, scenes: Path, out: Path) -> dict:
    if feature_set not in FEATURE_SETS:
        raise InputError(f"unknown feature set {feature_set!r}; expected one of {list(FEATURE_SETS)}")
    folder = FeatureSetFolder(Path(out))
    scene_folder = ScenesFolder(Path(scenes), fps=params.data.fps)
    loaded = scene_folder.load_all(params.features.scenes)  # fail before writing
    ensure_writable_dir(folder.path, f"the {feature_set} expert features")
    summary = {}
    for name in tqdm(params.features.scenes, desc=f"features {feature_set}", unit="scene"):
        scene = loaded[name]
        t0 = time.perf_counter()
        expert = expert_demonstrations(scene, feature_set, params.env, params.features)
        tr, cols = expert.trajectories, expert.cols
        svf = save_expert(folder.expert(name), scene=name, feature_set=feature_set, dim=expert.dim,
                          scene_sha256=scene_folder.sha256(name),
                          ped_ids=scene.ped_ids, cols=cols, tr=tr, svf=expert.svf)
        # No timings in the file: identical inputs give identical bytes, so DVC reruns nothing downstream.
        summary[name] = {"pedestrians": int(cols.size), "counted_states": int(tr.states.shape[0]),
                         "distinct_states": int(svf.states.shape[0]), "total_horizon": int(tr.horizon.sum())}
        tqdm.write(f"{feature_set}/{name}: {cols.size} pedestrians, {svf.states.shape[0]} distinct states "
                   f"({time.perf_counter() - t0:.2f} s)")
    write_json(folder.summary_path, {"feature_set": feature_set, "dim": expert.dim, "scenes": summary})
    return summary
