"""Helpers of the report tests: a synthetic data tree of exactly the shape the report reads.

``write_tree(root, table=...)`` writes data/eval, data/models, data/recordings and data/scenes under
``root`` (plus an empty reports/ with a .gitkeep) and returns the folders. Means default to a
run in which every claim of docs/method.md §7 holds; ``FAILING`` overrides make them fail.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from socialnav.artifacts import MethodModels, SeedChoice, Selection
from socialnav.config import Params
from socialnav.io import with_json_digest, write_digest

SEGMENTS = [10, 25, 50, 100, 200]
LEARNED = ["irl_risk", "irl_sam_gc", "irl_vasquez_f1_gc", "irl_vasquez_f3_gc", "rl_risk"]
BASELINES = ["potential_field", "social_force", "orca", "straight_to_goal", "keep_course", "ground_truth"]
DATASETS = ["students001", "zara", "students003"]

# (success, collided, orientation change deg/step, drift scale) per method on students001: every claim holds.
HOLDING = {
    "irl_risk": (0.60, 0.10, 2.0, 1.0),
    "irl_sam_gc": (0.40, 0.15, 3.0, 1.3),
    "irl_vasquez_f1_gc": (0.45, 0.14, 2.6, 1.2),
    "irl_vasquez_f3_gc": (0.50, 0.16, 2.4, 1.1),
    "rl_risk": (0.30, 0.20, 4.0, 1.5),
    "potential_field": (0.69, 0.12, 5.0, 1.4),
    "social_force": (0.70, 0.08, 1.5, 1.2),
    "orca": (0.75, 0.05, 1.8, 1.3),
    "straight_to_goal": (0.20, 0.40, 0.0, 2.0),
    "keep_course": (0.10, 0.50, 0.0, 2.5),
    "ground_truth": (0.95, 0.30, 3.5, 0.0),
}
# Every claim fails: risk+IRL worst of the IRL variants, better than the potential field, rougher, ...
FAILING = {
    "irl_risk": (0.10, 0.30, 6.0, 3.0),
    "potential_field": (0.95, 0.05, 1.0, 1.0),
}


def metric_means(method: str, dataset: str, table: dict) -> dict[str, float]:
    success, collided, orient, drift = table[method] if method in table else HOLDING[method]
    zara = dataset == "zara"
    means = {
        "success": success,
        "goal_reached": min(success + 0.05, 1.0),
        "collided": collided,
        "collisions": 1.5 * collided,
        "timeout": max(1.0 - success - collided, 0.0),
        "orientation_change_deg": orient,
        "path_length": 8.0,
        "path_length_ratio": 1.1 + 0.1 * drift,
        "time_to_goal_s": 9.5,
        "min_ped_distance": 0.4 + 0.1 * success,
        "intimate_fraction": 0.05 * collided,
        "personal_fraction": 0.2 + collided,
        # The shared metrics and the blame columns (socialnav.eval.shared).
        "collided_by_agent": 0.6 * collided,
        "collided_by_pedestrian": 0.5 * collided,
        "spl": 0.9 * success,
        "col_ii": 0.5 * collided,
        "min_ttc_s": 2.0 + success,
        "jerk_mean": 10.0 + orient,
        "ade": 0.3 * drift,
        "fde": 0.5 * drift,
    }
    if method in LEARNED and method != "rl_risk":     # a learned reward: lower at high risk the better it avoids
        means["reward_high_risk"], means["reward_low_risk"] = -collided, 0.2
    for s in SEGMENTS:
        means[f"drift_{s}"] = drift * 0.01 * s * (1.5 if zara else 1.0)
        means[f"drift_acc_{s}"] = means[f"drift_{s}"] * 40
    return means


@dataclass
class Tree:
    root: Path
    eval: Path
    models: Path
    recordings: Path
    scenes: Path
    out: Path

    def run(self, params: Params | None = None):
        from pipeline.report import run

        # The fake tree holds exactly LEARNED and BASELINES (not the defaults, which may grow).
        default = Params.model_validate({"train": {"methods": LEARNED}, "eval": {"baselines": BASELINES}})
        return run(params or default, eval_dir=self.eval, models=self.models, recordings=self.recordings,
                   scenes=self.scenes, out=self.out, params_path=None)


def _metrics_entry(mean: float, learned: bool, n_seeds: int) -> dict:
    w = 0.02 + 0.01 * abs(mean)
    seeded = learned and n_seeds > 1
    out = {"mean": mean, "boot_lo": mean - w, "boot_hi": mean + w,
           "seed_lo": mean - 2 * w if seeded else None, "seed_hi": mean + 2 * w if seeded else None,
           "n_seeds": n_seeds}
    if seeded:      # two seeds, half a width either side of the mean
        out["per_seed"] = {str(s): mean + (s - (n_seeds - 1) / 2) * w for s in range(n_seeds)}
    return out


def write_tree(root: Path, table: dict | None = None, methods: list[str] | None = None,
               datasets: list[str] | None = None, seeds: tuple[int, ...] = (0, 1), n_episodes: int = 6) -> Tree:
    table = table or {}
    methods = methods if methods is not None else LEARNED + BASELINES
    datasets = datasets if datasets is not None else DATASETS
    tree = Tree(root, root / "data/eval", root / "data/models", root / "data/recordings", root / "data/scenes",
                root / "reports")
    tree.eval.mkdir(parents=True)
    tree.out.mkdir(parents=True)
    (tree.out / ".gitkeep").write_text("")
    rng = np.random.default_rng(0)
    for method in methods:
        learned = method in LEARNED or method == "irl_risk_ext"
        m_seeds = list(seeds) if learned else [0]
        for dataset in datasets:
            means = metric_means(method, dataset, table)
            folder = tree.eval / method / dataset
            folder.mkdir(parents=True)
            json.dump(with_json_digest({"method": method, "dataset": dataset, "n_episodes": n_episodes,
                                        "n_rows": n_episodes * len(m_seeds), "seeds": m_seeds,
                                        "metrics": {k: _metrics_entry(v, learned, len(m_seeds))
                                                    for k, v in means.items()}}),
                      (folder / "metrics.json").open("w"))
            rows = []
            for seed in m_seeds:
                for ped in range(n_episodes):
                    ok = ped < n_episodes * means["success"]
                    coll = int(rng.integers(0, 4)) if not ok else 0
                    row = {"method": method, "seed": seed, "dataset": dataset, "scene": f"{dataset}_scene",
                           "ped_id": ped, "outcome": "success" if ok else ("collision" if coll else "timeout"),
                           "steps": int(50 + 10 * ped), "horizon": 200, "success": ok, "goal_reached": ok,
                           "collided": coll > 0, "collisions": coll, "timeout": not ok and coll == 0}
                    row.update({k: v * (1 + 0.1 * ped) for k, v in means.items() if k not in row})
                    rows.append(row)
            episodes = pd.DataFrame(rows)
            episodes.to_parquet(folder / "episodes.parquet", index=False)
            rec = tree.recordings / method / dataset
            rec.mkdir(parents=True)
            index = episodes.copy()
            index.insert(0, "file", [f"seed{r.seed}_{r.scene}_ped{r.ped_id}.rrd" for r in index.itertuples()])
            for f in index["file"]:
                (rec / f).write_bytes(b"fake rrd")
            index.to_parquet(rec / "index.parquet", index=False)
            write_digest(rec / "index.parquet")
        if learned:
            sel = {}
            for seed in m_seeds:
                run = tree.models / method / "seeds" / f"seed_{seed}"
                run.mkdir(parents=True)
                it = np.arange(8)
                svf = 1.2 * np.exp(-it / (3 + seed)) + 0.1 + 0.05 * np.sin(it + seed)
                pd.DataFrame({"iteration": it, "svf_diff": svf, "mean_return": -svf, "goal_rate": 0.1 * it,
                              "collision_rate": 0.1, "timeout_rate": 0.5, "solver_policy_loss": 0.1,
                              "solver_value_loss": 0.2, "solver_entropy": 3.5, "wall_s": 1.0 + it}
                             ).to_csv(run / "history.tsv", sep="\t", index=False)
                best = int(np.argmin(svf))
                sel[seed] = SeedChoice(iteration=best, svf_diff=float(svf[best]), goal_rate=0.1 * best,
                                       checkpoint_sha256=f"{seed:064x}", fingerprint="report-fixture")
            Selection(method=method, select_by="svf_diff", seeds=sel, best_seed=int(m_seeds[0])).write(
                MethodModels(tree.models, method).selection)
    tree.scenes.mkdir(parents=True)
    for i, scene in enumerate(["students001", "students003", "crowds_zara01", "crowds_zara02", "crowds_zara03"]):
        json.dump({"name": scene, "fps": 25.0, "n_pedestrians": 100 + i,
                   "length_frames": {"min": 50, "max": 900 + i, "mean": 300.5},
                   "length_paper": {"min": 48, "max": 898 + i, "mean": 298.5},
                   "concurrency": {"peak": 30 + i, "mean": 12.0}, "sha256": f"{i:064x}",
                   "interpolation": "linear"}, (tree.scenes / f"{scene}.json").open("w"))
    return tree
