"""Stage `reward_probe`: every learned reward on the demonstrations of every evaluation dataset, grouped by risk
(``socialnav.irl.reward_probe``).

Reads params sections train (methods, seeds, num_threads), eval (datasets, max_peds), env, features and
data.fps. Inputs: each learned-reward method's ``<models>/<method>/selected.json`` and the checkpoints it chose
(verified as `evaluate` does); the parsed scenes of eval.datasets (``<scenes>/<scene>.parquet``). It computes the
demonstrations of the pedestrians the evaluation replaces (the first eval.max_peds of each scene) in the method's
own feature set and in ``risk_ttc`` (whose blocks define the groups), as the `features` stage does, so any scene
can be probed. Methods that learn no reward (rl_risk, bc_*, gail_*) are left out. Writes
``out`` (JSON, atomically)::

    {"groups": "risk_ttc", "methods": {"<method>": {"feature_set": ..., "datasets": {"<dataset>": {
        "n": {"<group>": rows}, "seeds": {"<k>": {"<group>": mean R, "std": sd of R}}}}}}}
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import torch

from socialnav.artifacts import MethodModels, ScenesFolder, Selection
from socialnav.config import Params
from socialnav.demos.svf import StateTrajectories, collect_states
from socialnav.env.replay import EnvParams
from socialnav.errors import InputError
from socialnav.features.core import make_feature_set
from socialnav.io import write_json
from socialnav.irl.reward_probe import GROUP_SET, GROUPS, aligned, probe, risk_groups
from socialnav.methods import learned_spec
from socialnav.rl.checkpoint import load_policy
from socialnav.selection.checked import verified_checkpoints


def run(params: Params, models: Path, scenes: Path, out: Path) -> dict:
    folder = ScenesFolder(Path(scenes), fps=params.data.fps)
    group_set = make_feature_set(GROUP_SET, params.features, EnvParams.from_config(params.env, params.data.fps))

    @cache
    def demonstrations(feature_set: str, name: str) -> StateTrajectories:
        scene = folder.load(name)
        env = EnvParams.from_config(params.env, scene.fps)
        n = scene.n_peds if params.eval.max_peds is None else min(params.eval.max_peds, scene.n_peds)
        return collect_states(scene, np.arange(n), env, make_feature_set(feature_set, params.features, env))

    def states(feature_set: str, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
        """The demonstrations' state rows of the scenes ``names`` (pooled) in ``feature_set`` and in the groups'."""
        own, ref = [], []
        for name in names:
            mine, theirs = demonstrations(feature_set, name), demonstrations(GROUP_SET, name)
            if not aligned(mine, theirs):   # pragma: no cover - one scene, one replay: a guard of the layouts
                raise InputError(f"{name}: the demonstrations in {feature_set} and {GROUP_SET} differ in their rows")
            own.append(mine.states)
            ref.append(theirs.states)
        return np.concatenate(own), np.concatenate(ref)

    torch.set_num_threads(params.train.num_threads)
    methods: dict[str, dict] = {}
    for method in params.train.methods:
        spec = learned_spec(method)
        if not spec.learns_reward:
            continue
        trained = MethodModels(Path(models), method)
        selection = Selection.read(trained.selection, method)
        nets = {}
        for seed, checkpoint in verified_checkpoints(selection, trained.runs, list(params.train.seeds)).items():
            _, net, _ = load_policy(checkpoint)
            if net is None:
                raise InputError(f"{checkpoint}: {method} learns a reward, but its checkpoint holds none")
            nets[seed] = net

        datasets = {}
        for dataset, scene_names in params.eval.datasets.items():
            rows, ref = states(spec.policy_features(), tuple(scene_names))
            masks = risk_groups(ref, group_set)
            seeds = {}
            for seed, net in nets.items():
                def reward(x: np.ndarray, net=net) -> np.ndarray:
                    with torch.no_grad():
                        return net(torch.as_tensor(x, dtype=torch.float32)).numpy()
                seeds[str(seed)] = probe(reward, rows, masks)
            datasets[dataset] = {"n": {g: int(masks[g].sum()) for g in GROUPS}, "seeds": seeds}
        methods[method] = {"feature_set": spec.policy_features(), "datasets": datasets}
        print(f"{method}: its reward on the demonstrations of {', '.join(datasets)} ({len(nets)} seed(s))")
    result = {"groups": GROUP_SET, "methods": methods}
    write_json(out, result)
    print(f"-> {out}")
    return result
