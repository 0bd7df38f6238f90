"""Evaluate one method on the scenes of one dataset: the episodes table, its summary, which episodes to record.

The `evaluate` and `record` stages, `socialnav bench` and `socialnav ablate` all evaluate
through these functions, so an episode is the same episode wherever it is run:

- :func:`evaluate_method`: every (seed, scene, pedestrian) episode, with drift, as one
  episodes table (one row per episode: ``socialnav.eval.metrics``) plus the traces;
- :func:`summarize_episodes`: the ``metrics.json`` contents (bootstrap over episodes, t
  interval over the per-seed means);
- :func:`select_recorded`, :func:`records_every_episode`: the episodes ``record`` asks to record;
- :func:`evaluate_episode`: the one episode in which the agent replaces one pedestrian.

Each function takes the params sections it reads, never the whole ``Params``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from socialnav.artifacts import EvalMetrics
from socialnav.config import BaselinesConfig, EnvConfig, EvalConfig, FeaturesConfig, RecordConfig
from socialnav.control.registry import make_controller
from socialnav.data.scene import Scene
from socialnav.env.crowd import CrowdParams
from socialnav.env.replay import EnvParams
from socialnav.eval.metrics import (
    FAILURE_COLUMNS,
    METRIC_COLUMNS,
    add_drift,
    drift_columns,
    episode_metrics,
    failure_metrics,
)
from socialnav.eval.rollout import drift, forecast, rollout_scene
from socialnav.eval.shared import SHARED_COLUMNS, shared_metrics
from socialnav.eval.stats import summarize
from socialnav.eval.trace import EpisodeTrace
from socialnav.methods import is_learned

BOOTSTRAP_SEED = 0   # the bootstrap's Generator seed: intervals are reproducible
FORECAST_COLUMNS = ("ade", "fde")   # at 4.8 s against the replaced human (m; socialnav.eval.rollout.forecast)


def evaluate_method(method: str, dataset: str, scenes: dict[str, Scene], runs: Mapping[int, Path | None], *,
                    env: EnvConfig, features: FeaturesConfig, baselines: BaselinesConfig, cfg: EvalConfig,
                    device: str = "cpu", drift_segments: list[int] | None = None,
                    with_forecast: bool | None = None, crowd: CrowdParams | None = None,
                    record_risk: bool = True, progress: bool = True,
                    on_job: Callable[[list[EpisodeTrace], pd.DataFrame], None] | None = None,
                    ) -> tuple[pd.DataFrame, list[EpisodeTrace]]:
    """Episodes table (with drift) and traces of every (seed, scene, pedestrian), in that order.

    ``runs``: ``{seed: checkpoint}`` (a learned method) or ``{0: None}`` (a baseline). The table's columns:
    ``socialnav.eval.metrics``' (with drift), ``socialnav.eval.shared.SHARED_COLUMNS``, then
    :data:`FORECAST_COLUMNS` (with the forecast).
    ``drift_segments`` defaults to ``cfg.drift_segments``; ``[]`` skips drift (``ablate``).
    ``with_forecast``: add ADE/FDE at 4.8 s (:data:`FORECAST_COLUMNS`, ``socialnav.eval.rollout.forecast``); by
    default with drift (the two short-horizon evaluations), not without.
    ``crowd``: the reactive crowd's constants (``socialnav.env.crowd``); None: ``cfg.crowd``'s
    (:func:`crowd_params`: None, the replay, unless ``eval.crowd: reactive``). Drift and the forecast
    replay the pedestrians either way.
    ``on_job(traces, table)`` is called after each (seed, scene)'s rollout, before its drift, with
    its traces and episodes rows without drift (the evaluate stage writes their recordings meanwhile,
    in another process).
    """
    segments = cfg.drift_segments if drift_segments is None else drift_segments
    crowd = crowd_params(cfg) if crowd is None else crowd
    with_forecast = bool(segments) if with_forecast is None else with_forecast
    tables, traces = [], []
    jobs = [(seed, name) for seed in runs for name in scenes]
    for seed, name in tqdm(jobs, desc=f"evaluate {method} {dataset}", unit="scene", disable=not progress):
        scene = scenes[name]
        env_params = EnvParams.from_config(env, fps=scene.fps)
        controller = make_controller(method, env_params, baselines, features, runs[seed], device=device)
        n = scene.n_peds if cfg.max_peds is None else min(cfg.max_peds, scene.n_peds)
        cols = np.arange(n)
        tr = rollout_scene(scene, cols, controller, env_params, features, method=method, seed=seed,
                           dataset=dataset, record_risk=record_risk, crowd=crowd)
        table = episode_metrics(tr, env_params.dt, cfg.intimate, cfg.personal)
        if on_job is not None:
            on_job(tr, table)      # before drift: its segments take most of the time, recordings are written meanwhile
        drifts = [drift(scene, cols, controller, env_params, s) for s in segments]
        # The shared metrics after drift: the earlier columns (and metrics.json's draws) stay as they were.
        parts = [add_drift(table, drifts), shared_metrics(tr, scene, env_params)]
        if with_forecast:
            f = forecast(scene, cols, controller, env_params)
            parts.append(pd.DataFrame({"ade": f.ade, "fde": f.fde}))
        parts.append(failure_metrics(tr))    # last, as in summarize_episodes
        tables.append(pd.concat(parts, axis=1))
        traces.extend(tr)
    return pd.concat(tables, ignore_index=True), traces


def crowd_params(cfg: EvalConfig) -> CrowdParams | None:
    """The reactive crowd of ``eval.crowd: reactive`` (its reaction distance and rejoin time), None for replay."""
    if cfg.crowd == "replay":
        return None
    return CrowdParams(reaction_distance=cfg.crowd_reaction_distance, rejoin_time=cfg.crowd_rejoin_time)


def summarize_episodes(method: str, dataset: str, episodes: pd.DataFrame, seeds: list[int],
                       cfg: EvalConfig) -> EvalMetrics:
    """``metrics.json`` of an episodes table: every metric's mean, bootstrap and across-seed intervals.

    The shared metrics come last: one Generator draws every interval in column order, so adding them left
    every earlier metric's interval as it was.
    """
    columns = list(METRIC_COLUMNS) + drift_columns(cfg.drift_segments) + list(SHARED_COLUMNS)
    columns += [c for c in FORECAST_COLUMNS if c in episodes.columns]
    columns += [c for c in FAILURE_COLUMNS if c in episodes.columns]   # last: the earlier draws stay as they were
    return EvalMetrics(
        method=method, dataset=dataset, n_episodes=int(len(episodes) // max(len(seeds), 1)),
        n_rows=int(len(episodes)), seeds=tuple(int(s) for s in sorted(seeds)),
        metrics=summarize(episodes, columns, cfg.bootstrap, cfg.confidence, BOOTSTRAP_SEED),
    )


def records_every_episode(rec: RecordConfig, method: str) -> bool:
    """Whether ``record`` asks for every episode of ``method`` (``all``, and the method not left out)."""
    return rec.episodes == "all" and (rec.methods is None or method in rec.methods)


def select_recorded(rec: RecordConfig, method: str, episodes: pd.DataFrame, seed: int) -> list[int]:
    """Rows of ``episodes`` (= indices of its traces) to record.

    ``all``: every row; ``sample``: of one seed (the best seed of a learned method), the first
    ``per_dataset`` episodes of the dataset plus, among all its episodes, up to ``per_dataset``
    further ones with a collision; ``none`` (or a method not in record.methods): nothing.
    """
    if rec.episodes == "none" or (rec.methods is not None and method not in rec.methods):
        return []
    if rec.episodes == "all":
        return list(range(len(episodes)))
    rows = np.flatnonzero(episodes["seed"].to_numpy() == seed)
    first = rows[:rec.per_dataset]
    taken = set(first.tolist())
    collided = rows[episodes["collided"].to_numpy()[rows]]
    extra = [int(i) for i in collided if int(i) not in taken][:rec.per_dataset]
    return sorted(first.tolist() + extra)


def evaluate_episode(method: str, dataset: str, scene: Scene, ped: int, seed: int, checkpoint: Path | None, *,
                     env: EnvConfig, features: FeaturesConfig, baselines: BaselinesConfig,
                     device: str = "cpu") -> EpisodeTrace:
    """The evaluation episode in which the agent replaces pedestrian ``ped`` of ``scene`` (as in evaluate)."""
    env_params = EnvParams.from_config(env, fps=scene.fps)
    controller = make_controller(method, env_params, baselines, features, checkpoint, device=device)
    col = np.array([scene.column(ped)])
    (trace,) = rollout_scene(scene, col, controller, env_params, features, method=method,
                             seed=seed if is_learned(method) else 0, dataset=dataset)
    return trace
