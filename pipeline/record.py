"""Command `record`: the scene layers of a dataset (stage `record_scenes`), or one episode's recording on demand.

- ``--scene-layer``: ``<out>/<scene>.rrd`` for every scene of the dataset: the replayed crowd,
  written once per scene (``socialnav.viz.scene_layer``); every episode file of the scene
  (the evaluate stages) pools with it in the viewer.
- otherwise: runs the same deterministic evaluation rollout as `evaluate` (``socialnav.eval.evaluate``)
  for one pedestrian of one dataset and writes ``<out>/<method>__<dataset>__seed<k>__<scene>__ped<id>.rrd``.
  A learned method loads the iteration that ``<models>/<method>/selected.json`` names for the
  seed, from ``<models>/<method>/seeds/seed_<k>/`` (``socialnav.artifacts.MethodModels``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from socialnav.artifacts import MethodModels, ScenesFolder, Selection
from socialnav.config import METHODS, EvalConfig, Params
from socialnav.data.scene import Scene
from socialnav.errors import InputError
from socialnav.eval.evaluate import evaluate_episode
from socialnav.methods import SCHEDULED_FORM, is_learned, is_method


def find_scene(cfg: EvalConfig, dataset: str, ped: int, scene: str | None, scenes: Path,
               fps: float | None = None) -> Scene:
    """The scene of ``dataset`` that holds pedestrian ``ped`` (``scene`` if given, else the first with that id)."""
    names = cfg.scenes_of(dataset)
    if scene is not None and scene not in names:
        raise InputError(f"scene {scene!r} is not part of dataset {dataset!r} ({names})")
    folder = ScenesFolder(Path(scenes), fps=fps)
    for name in [scene] if scene is not None else names:
        s = folder.load(name)
        if np.any(s.ped_ids == ped):
            return s
    raise InputError(f"no pedestrian with id {ped} in {scene or names} of dataset {dataset!r}")


def checkpoint(method: str, seed: int, models: Path) -> Path | None:
    """The selected checkpoint of ``seed`` (None for a baseline)."""
    if not is_learned(method):
        return None
    from socialnav.selection.checked import verified_checkpoints

    trained = MethodModels(Path(models), method)
    return verified_checkpoints(Selection.read(trained.selection, method), trained.runs, [seed])[seed]


def scene_layers(params: Params, dataset: str, scenes: Path, out: Path) -> dict[str, int]:
    """Write the scene layer of every scene of ``dataset`` into ``out`` (replaced as a whole); ``{file: bytes}``."""
    from socialnav.viz.scene_layer import write_scene_layers

    params.eval.scenes_of(dataset)   # an unknown dataset fails here, naming the known ones
    folder = ScenesFolder(Path(scenes), fps=params.data.fps)
    sizes = write_scene_layers(Path(out), [folder.load(n) for n in params.eval.datasets[dataset]], params.env)
    for name, size in sizes.items():
        print(f"{Path(out) / name}: {size / 1e6:.1f} MB")
    return sizes


def run(params: Params, method: str, dataset: str, ped: int, seed: int, scene: str | None, scenes: Path,
        models: Path, out: Path) -> Path:
    """Write the recording of one episode into ``out``; return its path."""
    from socialnav.viz.episode import recording_name, write_recording

    if not is_method(method):
        raise InputError(f"unknown method {method!r}; expected one of {list(METHODS)} or {SCHEDULED_FORM}")
    sc = find_scene(params.eval, dataset, ped, scene, Path(scenes), params.data.fps)
    trace = evaluate_episode(method, dataset, sc, ped, seed, checkpoint(method, seed, Path(models)),
                             env=params.env, features=params.features, baselines=params.baselines,
                             device=params.train.device)
    path = Path(out) / recording_name(trace)
    size = write_recording(path, sc, trace, params.env, params.features)
    print(f"{path}: {size / 1e3:.0f} KB, {trace.n_steps} steps")
    return path
