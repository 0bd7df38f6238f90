"""`socialnav bench`: throughput of the hot paths, printed as a table and as JSON.

``socialnav bench --json bench.json`` writes these keys, stable from one version to the next (a
key is null when its group was not run; ``socialnav bench --against old.json`` prints the ratio of
each to an earlier file, measured on the same machine):

- ``decision_step_per_s`` (group ``env``): decisions per second of ``step_decision`` + the risk
  features at ``env.control_every`` frames per decision on the fixed schedule (``env.decide_on:
  interval``; ``details`` has the event rules), every pedestrian of the scene in lock-step (B = 430
  for students003), random actions, collisions not terminating;
- ``a2c_decisions_per_s`` (``a2c``): ``rl.n_steps`` × B decisions / the seconds of one A2C update
  (rollout with policy inference and the learned reward, then the gradient step) of irl_risk;
- ``ppo_decisions_per_s`` (``gym``, with the sb3 extra): the same for one SB3 PPO update;
- ``svf_pass_s`` (``svf``): one agent-SVF pass: a greedy lock-step rollout of an untrained policy
  from every pedestrian of the scene, counted;
- ``irl_iteration_s`` (``irl``): one MEDIRL iteration at the params' budget
  (``irl.rl_updates_per_iter`` A2C updates, the SVF pass, the reward update);
- ``evaluate_episodes_per_s`` (``eval``): episodes per second of evaluating potential_field on
  students001 with drift at every ``eval.drift_segments``, no recordings;
- ``pool_s`` (``pool``): pooling the training scenes of the first fold of ``benchmark.folds`` into one scene
  (``socialnav.demos.expert.training_set``'s ``Scene.concat`` and its views), what every benchmark training
  process does first; ``details.pool`` has the pooled scene's size and the resident memory it took (MB). Only
  with ``--what pool``, after `socialnav parse` (it reads the parsed scenes);
- ``fold_iteration_s`` (``fold``): one MEDIRL iteration of irl_risk at a benchmark fold's scale: the first fold of
  ``benchmark.folds`` pooled (its training scenes, :meth:`Params.fold`), ``benchmark.pool_sample`` slots, the
  params' ``env.decide_on`` and ``irl.rl_updates_per_iter`` A2C updates, then one SVF pass of a ``pool_sample``
  draw and the reward step: the median of 3 iterations after the first (``details.fold`` has the A2C update and
  the SVF pass of that scale apart). Only with ``--what fold``, after `socialnav parse`;
- ``record`` (``record``): the evaluate stage (``socialnav evaluate``, one process each, start-up
  included) on students001 (potential_field, 410 episodes) with ``record.episodes: all`` against
  ``none``: ``off_s``, ``on_s``, ``ratio`` (on / off), ``files``, ``mean_kb``;
- ``lock_commit_s`` (``lock``): recording one finished stage, as `socialnav repro` does (:mod:`socialnav.lockfile`),
  in a dvc.lock of 350 entries of ≈ 2 kB, the size of the benchmark's at its end (0.7 MB); ``details.lock`` has
  DVC's own re-read and rewrite of the file (``dvc_dump_s``, what ``dump_stages`` does) and the file's size. Only
  with ``--what lock``.

Every other figure (each feature set, the expert SVF, the Gymnasium adapter, …) is under ``details``.
Each figure is the best (or, for updates, the median) of a few repeats, single process, one torch
thread (``train.num_threads``).
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from socialnav.artifacts import ScenesFolder
from socialnav.config import Params
from socialnav.data.scene import Scene
from socialnav.demos.svf import collect_states
from socialnav.env.replay import EnvParams, reset, step
from socialnav.errors import InputError, shown
from socialnav.features.core import make_feature_set
from socialnav.io import ensure_writable_dir, write_json
from socialnav.methods import FEATURE_SETS

if TYPE_CHECKING:
    from socialnav.eval.trace import EpisodeTrace
    from socialnav.irl.medirl import Medirl

GROUPS = ("env", "svf", "a2c", "irl", "eval", "record", "gym", "pool", "lock", "fold")
# What `socialnav bench` runs without --what: pool reads the benchmark's parsed scenes (ETH's are parsed, not read
# from the mirror in memory as the .vsp scenes are), so it runs only when asked for; lock times the runner, not a
# hot path of the method; fold, like pool, reads the parsed scenes of a benchmark fold.
DEFAULT_GROUPS = tuple(g for g in GROUPS if g not in ("pool", "lock", "fold"))
STABLE_KEYS = ("decision_step_per_s", "a2c_decisions_per_s", "ppo_decisions_per_s", "svf_pass_s", "irl_iteration_s",
               "evaluate_episodes_per_s", "record", "pool_s", "lock_commit_s", "fold_iteration_s")


def _scene(params: Params, scenes: Path, name: str) -> Scene:
    """A parsed scene, or (not parsed yet) the one parsed from the data mirror's .vsp in memory."""
    folder = ScenesFolder(Path(scenes), fps=params.data.fps)
    if folder.parquet(name).exists():
        return folder.load(name)
    from socialnav.data.fetch import resolve_mirror
    from socialnav.data.vsp import load_vsp_scene

    mirror = resolve_mirror(None, params.data.mirror)
    if mirror is None or not (mirror / f"{name}.vsp").exists():
        raise InputError(f"{folder.parquet(name)}: not found, and no data mirror with {name}.vsp (run "
                         "`socialnav parse` or set SOCIALNAV_DATA_MIRROR)")
    return load_vsp_scene(mirror / f"{name}.vsp", name, params.data).scene


def _best_of(fn: Callable[[], float], repeats: int = 3) -> float:
    return min(fn() for _ in range(repeats))


def bench_env(scene: Scene, params: Params, steps: int) -> dict:
    env = EnvParams.from_config(params.env, fps=scene.fps)
    cols = np.arange(scene.n_peds)
    actions = np.random.default_rng(0).integers(0, 35, (steps, cols.size))
    out = {}
    for name in (None, *FEATURE_SETS):
        fs = make_feature_set(name, params.features, env) if name else None

        def once(fs=fs) -> float:
            s, obs = reset(scene, cols, env)
            t0 = time.perf_counter()
            for a in actions:
                s, obs = step(scene, s, a, env, terminate_on_collision=False)
                if fs is not None:
                    fs(obs)
            return time.perf_counter() - t0

        out["step" if name is None else f"step+{name}"] = steps * cols.size / _best_of(once)
    out["step_decision+risk"] = bench_decisions(scene, params, steps)
    for rule in ("new_high", "any_change"):   # the decision step with env.decide_on's event rule (training's)
        out[f"step_decision+risk+{rule}"] = bench_decisions(scene, params, steps, decide_on=rule)
    return out


def bench_decisions(scene: Scene, params: Params, steps: int, decide_on: str = "interval") -> float:
    """Decisions/s of ``step_decision`` + risk features at ``env.control_every``, all pedestrians in lock-step,
    on the fixed schedule (``decide_on: interval``, the stable key) or with an event rule (decisions end
    early at the rule's events, so there are more of them per frame)."""
    from socialnav.env.replay import step_decision

    env = EnvParams.from_config(params.env.model_copy(update={"decide_on": decide_on}), fps=scene.fps)
    fs = make_feature_set("risk", params.features, env)
    cols = np.arange(scene.n_peds)
    actions = np.random.default_rng(0).integers(0, 35, (max(steps // env.control_every, 10), cols.size))

    def once() -> float:
        s, _ = reset(scene, cols, env)
        t0 = time.perf_counter()
        for a in actions:
            s, obs = step_decision(scene, s, a, env, terminate_on_collision=False, events=fs.events)
            fs(obs)
        return time.perf_counter() - t0

    return actions.size / _best_of(once, 5)


def bench_svf(scene: Scene, params: Params) -> dict:
    env = EnvParams.from_config(params.env, fps=scene.fps)
    fs = make_feature_set("risk", params.features, env)
    cols = np.arange(scene.n_peds)

    def expert() -> float:
        t0 = time.perf_counter()
        collect_states(scene, cols, env, fs).svf()
        return time.perf_counter() - t0

    out = {"expert_svf_s": _best_of(expert)}
    try:
        import torch

        from socialnav.rl.networks import PolicyNet
    except ImportError:  # pragma: no cover
        return out
    gen = torch.Generator().manual_seed(0)
    policy = PolicyNet(fs.dim, params.rl.hidden)
    with torch.no_grad():
        for p in policy.parameters():
            p.copy_(torch.randn(p.shape, generator=gen) * 0.05)

    def act(obs, phi):
        return policy.greedy(torch.from_numpy(phi.astype(np.float32))).numpy()

    def agent() -> float:
        t0 = time.perf_counter()
        collect_states(scene, cols, env, fs, act=act).svf()
        return time.perf_counter() - t0

    out["agent_svf_s"] = _best_of(agent, 2)
    return out


def run(params: Params, scenes: Path, scene: str, steps: int, what: list[str] | None,
        json_out: Path | None, against: Path | None = None) -> dict:
    groups = list(what or DEFAULT_GROUPS)
    unknown = [g for g in groups if g not in GROUPS]
    if unknown:
        raise InputError(f"unknown bench group(s) {unknown}; expected some of {list(GROUPS)}")
    old = _read_against(against) if against is not None else None
    if json_out is not None:
        ensure_writable_dir(Path(json_out).parent, "the benchmark figures")
    import platform

    import torch

    torch.set_num_threads(params.train.num_threads)
    sc = _scene(params, scenes, scene)
    details: dict = {}
    if "env" in groups:
        details["agent_steps_per_s"] = bench_env(sc, params, steps)
    if "svf" in groups:
        details["svf"] = bench_svf(sc, params)
    details.update(_optional_benches(sc, params, groups, scenes, steps))
    training, evaluation, gym = details.get("training", {}), details.get("evaluation", {}), details.get("gym", {})
    result: dict = {
        "date": time.strftime("%Y-%m-%d"), "scene": scene, "batch": int(sc.n_peds),
        "control_every": params.env.control_every, "cpu_count": os.cpu_count(),
        "torch_threads": torch.get_num_threads(), "machine": platform.processor() or platform.machine(),
        "decision_step_per_s": details.get("agent_steps_per_s", {}).get("step_decision+risk"),
        "a2c_decisions_per_s": training.get("a2c_agent_steps_per_s"),
        "ppo_decisions_per_s": gym.get("sb3_ppo_agent_steps_per_s"),
        "svf_pass_s": details.get("svf", {}).get("agent_svf_s"),
        "irl_iteration_s": training.get("irl_iteration_s"),
        "evaluate_episodes_per_s": evaluation.get("evaluate_episodes_per_s"),
        "record": details.pop("record", None),
        "pool_s": details.get("pool", {}).get("pool_s"),
        "lock_commit_s": details.get("lock", {}).get("lock_commit_s"),
        "fold_iteration_s": details.get("fold", {}).get("fold_iteration_s"),
        "details": details,
    }
    _print_table(result, old)
    if json_out is not None:
        write_json(json_out, result)
    return result


def _read_against(path: Path) -> dict:
    """An earlier ``--json`` file (its stable keys), InputError naming it otherwise."""
    try:
        old = json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        raise InputError(f"{path}: cannot read an earlier bench --json file ({e})") from None
    if not isinstance(old, dict) or not any(k in old for k in STABLE_KEYS):
        raise InputError(f"{path}: expected a `socialnav bench --json` file with keys {list(STABLE_KEYS)}")
    # Every figure is a ratio's denominator or numerator: a positive finite number (or null: its group did not run).
    bad = []
    for key in STABLE_KEYS:
        value = old.get(key)
        if key == "record" and isinstance(value, dict):
            key, value = "record.ratio", value.get("ratio")
        if value is not None and not _positive(value):
            bad.append(f"{key} {shown(value, 40)}")
    if bad:
        raise InputError(f"{path}: expected each figure to be a positive number or null, got {', '.join(bad)}")
    return old


def _positive(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0


def _optional_benches(scene: Scene, params: Params, groups: list[str], scenes: Path, steps: int = 200) -> dict:
    out: dict = {}
    if "a2c" in groups or "irl" in groups:
        out["training"] = bench_training(scene, params, a2c="a2c" in groups, irl="irl" in groups)
    if "eval" in groups:
        out["evaluation"] = bench_evaluation(_scene(params, scenes, "students001"), params)
    if "record" in groups:
        out["record"] = bench_record(_scene(params, scenes, "students001"), params)
    if "gym" in groups:
        out["gym"] = bench_gym(scene, params, steps)
    if "pool" in groups:
        out["pool"] = bench_pool(params, scenes)
    if "lock" in groups:
        out["lock"] = bench_lock()
    if "fold" in groups:
        out["fold"] = bench_fold(params, scenes)
    return out


def bench_fold(params: Params, scenes: Path, iterations: int = 3) -> dict:
    """A MEDIRL iteration of irl_risk at the scale of the first benchmark fold (see the module docstring): the median
    of ``iterations`` after the first, then one A2C update and one SVF pass of that trainer apart (medians of 3)."""
    from socialnav.demos.expert import expert_demonstrations
    from socialnav.runs import build_trainer, chosen_demonstrations

    fold = next(iter(params.benchmark.folds))
    fp = params.fold(fold)
    fp = fp.model_copy(update={"rl": fp.rl.model_copy(update={"solver": "a2c"})})
    parts = [_scene(fp, scenes, name) for name in fp.train.scenes]
    experts = [expert_demonstrations(part, "risk", fp.env, fp.features) for part in parts]
    scene, expert = chosen_demonstrations(fp, "irl_risk", parts, experts)
    trainer = cast("Medirl", build_trainer(fp, "irl_risk", scene, expert, seed=0))   # irl_risk: a Medirl
    trainer.run_iteration()            # iteration 0: the SVF of the initial policy only
    times = []
    for _ in range(iterations):
        t0 = time.perf_counter()
        trainer.run_iteration()
        times.append(time.perf_counter() - t0)

    def update() -> float:
        t = time.perf_counter()
        trainer.solver.train(1)
        return time.perf_counter() - t

    def svf() -> float:
        cols, _ = trainer.iteration_sample()
        t = time.perf_counter()
        trainer.agent_trajectories(cols).svf()
        return time.perf_counter() - t

    return {"fold_iteration_s": float(np.median(times)), "fold": fold, "fold_pedestrians": int(scene.n_peds),
            "fold_slots": int(trainer.solver.batch), "fold_updates_per_iter": float(fp.irl.rl_updates_per_iter),
            "fold_a2c_update_s": float(np.median([update() for _ in range(3)])),
            "fold_svf_pass_s": float(np.median([svf() for _ in range(3)]))}


def _resident_mb() -> float:
    """This process's resident memory now, MB (Linux ``/proc/self/statm``; NaN elsewhere)."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, IndexError, ValueError):
        return float("nan")
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def bench_pool(params: Params, scenes: Path) -> dict:
    """Seconds to pool the first benchmark fold's training scenes into one (best of 3) and the memory it holds."""
    import gc

    from socialnav.demos.expert import training_gaps

    fold, spec = next(iter(params.benchmark.folds.items()))
    parts = [_scene(params, scenes, name) for name in spec.train]
    gaps = training_gaps(parts, params.env.horizon_factor)

    def once() -> float:
        t = time.perf_counter()
        Scene.concat(parts, fold, gaps)
        return time.perf_counter() - t

    seconds = _best_of(once)
    gc.collect()
    before = _resident_mb()
    pooled, _, _ = Scene.concat(parts, fold, gaps)
    held = _resident_mb() - before
    return {"pool_s": seconds, "fold": fold, "scenes": len(parts), "frames": int(pooled.n_frames),
            "pedestrians": int(pooled.n_peds), "present_cells": int(pooled.span_cells[0].size), "resident_mb": held}


def _lock_entry(i: int) -> dict:
    """A dvc.lock entry shaped like a benchmark stage's: 8 dependencies, 30 params, 2 outputs (≈ 2 kB)."""
    md5 = f"{i:032x}"
    return {f"bench_evaluate_baseline@fold{i % 5}-method{i}": {
        "cmd": f"socialnav evaluate --fold fold{i % 5} --method method{i} --out data/benchmark/fold{i % 5}/eval/m{i}",
        "deps": [{"path": f"socialnav/module_{j}.py", "hash": "md5", "md5": md5, "size": 1000 + j} for j in range(8)],
        "params": {"params.yaml": {f"section_{j // 10}.key_{j}": (1e-06 if j % 3 == 0 else j) for j in range(30)}},
        "outs": [{"path": f"data/benchmark/fold{i % 5}/eval/m{i}", "hash": "md5", "md5": md5 + ".dir",
                  "size": 123456, "nfiles": 4}, {"path": f"reports/m{i}.json", "hash": "md5", "md5": md5, "size": 99}],
    }}


def bench_lock(stages: int = 350) -> dict:
    """Seconds to record one stage in a dvc.lock of ``stages`` entries: this runner's write (``lock_commit_s``,
    best of 3) and DVC's re-read and rewrite of the whole file (``dvc_dump_s``, best of 3)."""
    import tempfile

    from dvc.utils.serialize import modify_yaml

    from socialnav.lockfile import LockFile, dumps

    data: dict[str, Any] = {"schema": "2.0", "stages": {}}
    for i in range(stages):
        data["stages"].update(_lock_entry(i))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "dvc.lock"
        path.write_text(dumps(data))
        size_kb = path.stat().st_size / 1024
        lock = LockFile(path)
        lock.put(_lock_entry(0))                     # the run's one read of the file, then its writes

        def ours() -> float:
            t = time.perf_counter()
            lock.put(_lock_entry(stages))
            return time.perf_counter() - t

        def dvc() -> float:
            t = time.perf_counter()
            with modify_yaml(str(path)) as d:
                d["stages"].update(_lock_entry(stages + 1))
            return time.perf_counter() - t

        return {"lock_commit_s": _best_of(ours), "dvc_dump_s": _best_of(dvc), "stages": stages, "kb": size_kb}


def bench_gym(scene: Scene, params: Params, steps: int) -> dict:
    """Raw lock-step decisions + risk features vs the Gymnasium adapter (and SB3's VecEnv), agent-steps/s.

    One agent-step = one decision of one slot (``k`` frames). Each measurement covers ``steps``
    frames (``steps // k`` decisions, at least 10) of random actions; the variants are timed in
    turn, 3 rounds, best of each (a shared machine's load then hits them alike).
    """
    try:
        from socialnav.gym.env import ReplayVectorEnv
    except ImportError:
        return {"skipped": "gymnasium is not installed: pip install -e '.[gym,sb3]'"}
    from socialnav.env.replay import step_decision

    try:
        from socialnav.rl.sb3_ppo import SlotsVecEnv
        have_sb3 = True
    except ImportError:
        have_sb3 = False
    cols = np.arange(scene.n_peds)
    out: dict = {}
    for k in sorted({1, params.env.control_every}):
        p = params.model_copy(update={"env": params.env.model_copy(update={"control_every": k})})
        env = EnvParams.from_config(p.env, fps=scene.fps)
        fs = make_feature_set("risk", p.features, env)
        actions = np.random.default_rng(0).integers(0, 35, (max(steps // k, 10), cols.size))

        def raw(env=env, fs=fs, actions=actions) -> float:
            s, _ = reset(scene, cols, env)
            t0 = time.perf_counter()
            for a in actions:
                s, obs = step_decision(scene, s, a, env, terminate_on_collision=False)
                fs(obs)
            return time.perf_counter() - t0

        def timed(make: Callable[[], Any], actions=actions) -> Callable[[], float]:
            def once() -> float:
                envs = make()
                t0 = time.perf_counter()
                for a in actions:
                    envs.step(a)
                return time.perf_counter() - t0
            return once

        def gym_env(p=p) -> ReplayVectorEnv:
            envs = ReplayVectorEnv(scene=scene, feature_set="risk", params=p, cols=cols)
            envs.reset(seed=0)
            return envs

        def sb3_env(p=p) -> object:
            venv = SlotsVecEnv(gym_env(p).slots)
            venv.reset()
            return venv

        variants = {f"step_decision+risk k={k}": raw, f"gym+risk k={k}": timed(gym_env)}
        if have_sb3:
            variants[f"sb3_vecenv+risk k={k}"] = timed(sb3_env)
        best = {name: np.inf for name in variants}
        for _ in range(3):
            for name, fn in variants.items():
                best[name] = min(best[name], fn())
        out.update({name: actions.size / t for name, t in best.items()})
        out[f"gym/raw k={k}"] = out[f"gym+risk k={k}"] / out[f"step_decision+risk k={k}"]
    if have_sb3:
        out.update(bench_sb3_ppo(scene, params))
    return out


def bench_sb3_ppo(scene: Scene, params: Params) -> dict:
    """Seconds per PPO update (rl.n_steps decisions × every pedestrian, then PPO's epochs) at the params' budget."""
    import torch

    from socialnav.rl.networks import PolicyNet
    from socialnav.rl.rewards import handcrafted_reward
    from socialnav.rl.sb3_ppo import SB3PPO

    env = EnvParams.from_config(params.env, fps=scene.fps)
    fs = make_feature_set("risk", params.features, env)
    policy = PolicyNet(fs.dim, params.rl.hidden, generator=torch.Generator().manual_seed(0))
    ppo = SB3PPO(scene, np.arange(scene.n_peds), env, fs, policy, params.rl, handcrafted_reward(params.rl),
                 np.random.default_rng(0))
    ppo.train(1)  # warm-up
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        ppo.train(1)
        times.append(time.perf_counter() - t0)
    update_s = float(np.median(times))
    return {"sb3_ppo_update_s": update_s, "sb3_ppo_agent_steps_per_s": params.rl.n_steps * ppo.batch / update_s}


def bench_training(scene: Scene, params: Params, a2c: bool, irl: bool) -> dict:
    """One A2C update and one IRL iteration of irl_risk at the params' budget, all pedestrians of the scene
    (A2C whatever ``rl.solver`` says: PPO has its own figure, ``bench_sb3_ppo``)."""
    from socialnav.demos.expert import expert_demonstrations
    from socialnav.runs import build_trainer

    params = params.model_copy(update={"rl": params.rl.model_copy(update={"solver": "a2c"})})
    expert = expert_demonstrations(scene, "risk", params.env, params.features)
    trainer = cast("Medirl", build_trainer(params, "irl_risk", scene, expert, seed=0))   # irl_risk: a Medirl
    out: dict = {}
    if a2c:
        trainer.solver.train(1)  # warm-up
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            trainer.solver.train(1)
            times.append(time.perf_counter() - t0)
        out["a2c_update_s"] = float(np.median(times))
        out["a2c_agent_steps_per_s"] = params.rl.n_steps * trainer.solver.batch / out["a2c_update_s"]
    if irl:
        trainer.run_iteration()  # iteration 0: the SVF of the initial policy only
        t0 = time.perf_counter()
        trainer.run_iteration()
        out["irl_iteration_s"] = time.perf_counter() - t0
        out["irl_iteration_updates"] = float(params.irl.rl_updates_per_iter)
    return out


def bench_evaluation(scene: Scene, params: Params) -> dict:
    """Evaluation of potential_field and ground_truth on a scene (drift included), and recordings of every episode."""
    import tempfile

    import pandas as pd

    from socialnav.eval.evaluate import evaluate_method

    out: dict = {"evaluation_scene": scene.name, "evaluation_episodes": scene.n_peds}
    traces: list[EpisodeTrace] = []
    for method in ("potential_field", "ground_truth"):
        t0 = time.perf_counter()
        episodes, traces = evaluate_method(method, scene.name, {scene.name: scene}, {0: None}, env=params.env,
                                           features=params.features, baselines=params.baselines, cfg=params.eval,
                                           progress=False)
        out[f"evaluate_{method}_s"] = time.perf_counter() - t0
    out["evaluate_episodes_per_s"] = scene.n_peds / out["evaluate_potential_field_s"]
    from socialnav.viz.writer import write_recordings

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        index = write_recordings(Path(tmp) / "rec", traces, {scene.name: scene}, pd.DataFrame(episodes),
                                 params.env, params.features)
        out["record_all_s"] = time.perf_counter() - t0
        sizes = [(Path(tmp) / "rec" / f).stat().st_size for f in index["file"]]
        out["recording_mean_kb"] = float(np.mean(sizes) / 1024)
        out["recordings_total_mb"] = float(np.sum(sizes) / 2**20)
    return out


def bench_record(scene: Scene, params: Params, method: str = "potential_field") -> dict:
    """The evaluate stage (``socialnav evaluate``, a process each) on one scene with every episode recorded
    against none, alternated, best of two each."""
    import subprocess
    import sys
    import tempfile

    import yaml

    n = min(scene.n_peds, params.eval.max_peds or scene.n_peds)
    out: dict = {"dataset": scene.name, "method": method, "episodes": n}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "scenes").mkdir()
        ScenesFolder(root / "scenes").save(scene)      # with its sha256 (what evaluate checks)
        times: dict[str, list[float]] = {"none": [], "all": []}
        for rnd in range(2):                       # alternated, so a change in the machine's load hits both
            for mode in ("none", "all"):
                raw = params.model_dump(mode="json", by_alias=True)
                raw["eval"]["datasets"] = {scene.name: [scene.name]}
                raw["record"]["episodes"] = mode
                (root / "params.yaml").write_text(yaml.safe_dump(raw))
                cmd = [sys.executable, "-m", "pipeline.cli", "evaluate", "--method", method, "--dataset", scene.name,
                       "--scenes", str(root / "scenes"), "--out", str(root / f"eval_{mode}_{rnd}"),
                       "--recordings", str(root / f"rec_{mode}_{rnd}"), "-p", str(root / "params.yaml")]
                t0 = time.perf_counter()
                done = subprocess.run(cmd, capture_output=True, text=True)
                times[mode].append(time.perf_counter() - t0)
                if done.returncode != 0:
                    raise InputError(f"bench record: socialnav evaluate failed: {done.stderr.strip()[-500:]}")
        files = sorted((root / "rec_all_0").glob("*.rrd"))
        out.update(off_s=min(times["none"]), on_s=min(times["all"]), files=len(files),
                   mean_kb=float(np.mean([f.stat().st_size for f in files]) / 1024) if files else 0.0)
    out["ratio"] = out["on_s"] / out["off_s"]
    return out


def _print_table(result: dict, old: dict | None = None) -> None:
    print(f"socialnav bench {result['date']} — scene {result['scene']}, B = {result['batch']} lock-step episodes, "
          f"{result['control_every']} frames per decision, torch threads {result['torch_threads']}")
    for key in STABLE_KEYS:
        value = result.get(key)
        if key == "record" and value:
            line = (f"{value['off_s']:.1f} s off, {value['on_s']:.1f} s on ({value['ratio']:.2f}x, "
                    f"{value['files']} files, {value['mean_kb']:.1f} KB each)")
            ratio = ""
            if old and isinstance(old.get("record"), dict):
                ratio = f"   (was {old['record'].get('ratio', float('nan')):.2f}x)"
            print(f"  {key:<24} {line}{ratio}")
            continue
        if value is None:
            continue
        text = f"{value:>12,.0f}" if value >= 1000 else f"{value:>12.3f}"
        ratio = ""
        if old and isinstance(old.get(key), (int, float)) and old[key]:
            faster = value / old[key] if key.endswith("_per_s") else old[key] / value
            ratio = f"   {faster:5.2f}x as fast as {old[key]:,.3g}"
        print(f"  {key:<24} {text}{ratio}")
    print("  details:")
    rows = [(k, v) for k, v in result["details"].get("agent_steps_per_s", {}).items()]
    for group in ("svf", "training", "evaluation", "gym", "pool", "lock", "fold"):
        rows += [(k, v) for k, v in result["details"].get(group, {}).items() if isinstance(v, float)]
    width = max((len(k) for k, _ in rows), default=10)
    for k, v in rows:
        print(f"    {k:<{width}}  {v:>12,.0f}" if v >= 1000 else f"    {k:<{width}}  {v:>12.3f}")
