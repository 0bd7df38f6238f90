"""`socialnav ablate`: train and evaluate params variants × methods × seeds, one table row each.

Not a DVC stage: a research tool for choosing defaults (docs/ablations.md). Each job
(variant, method, seed) runs in its own worker process with one torch thread:

1. the variant is params.yaml with ``--set section.key=value`` overrides (validated like params.yaml);
2. the expert demonstrations of ``train.scenes`` are computed in the worker (≈ 1 s), so a
   variant may change anything that the features depend on (env.control_every, …);
3. the method is trained by its trainer (``socialnav.runs.build_trainer``: MEDIRL, BC, GAIL, AIRL) for its
   budget (``irl.iterations``, ``bc.epochs``, ...: ``socialnav.config.iterations_of``) into
   ``<work>/<fingerprint>/<method>/seeds/seed_<k>`` (``socialnav.artifacts.MethodModels``), and the iteration
   is selected by the method's rule (``train.select_by`` or its own), as the `select` stage does
   (``socialnav.selection``);
4. the selected policy is evaluated on the chosen evaluation datasets (no drift, no
   recordings): goal-reaching rate, collision rate, orientation change (deg/step).

Rows are appended to a TSV as jobs finish, so an interrupted sweep keeps what it measured. Each row ends
with its ``row_sha256`` (``socialnav.io.row_digest``), checked whenever the table is read (``--table``,
``--plot``, the next append): a damaged or hand-edited row is one error naming the file and line. Variant
names follow the scene name rule (no tab or newline can make up rows).
"""

from __future__ import annotations

import io
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import pandas as pd
from pydantic import ValidationError

from socialnav.config import (
    ConfigError,
    Params,
    check_name,
    iterations_of,
    load_params,
    parse_yaml,
    run_fingerprint,
    validation_message,
)
from socialnav.errors import InputError
from socialnav.io import atomic_path, end_with_parent, ignore_sigint, read_text, row_digest, sigint_blocked

COLUMNS = ("variant", "method", "seed", "dataset", "success", "collided", "goal_reached", "timeout",
           "orientation_change_deg", "best_iteration", "svf_diff", "train_goal_rate", "train_s", "reward_high_risk",
           "reward_low_risk")


ROW_DIGEST = "row_sha256"          # the last column: the digest of the row's other fields, as written
HEADER = "\t".join((*COLUMNS, ROW_DIGEST))
REBUILD = "rerun `socialnav ablate` for its variants (or move the file aside)"


def row_line(row: dict) -> str:
    """One TSV line of ``row`` (a dict with :data:`COLUMNS`), ending with its digest."""
    fields = [str(row[c]) for c in COLUMNS]
    return "\t".join([*fields, row_digest(fields)]) + "\n"


def read_table(path: Path) -> pd.DataFrame:
    """The ablation table at ``path`` (columns :data:`COLUMNS`) after checking the header and every row's digest;
    InputError naming the file and line otherwise."""
    path = Path(path)
    text = read_text(path, "an ablation table", missing="no ablation results (run `socialnav ablate` first)")
    lines = text.split("\n")
    if lines[0] != HEADER:
        hint = " (written before rows carried a digest)" if lines[0] == "\t".join(COLUMNS) else ""
        raise InputError(f"{path}:1: expected the header {HEADER!r}{hint}; {REBUILD}")
    if lines[-1] != "":
        raise InputError(f"{path}:{len(lines)}: the last row has no end of line (cut short); {REBUILD}")
    for number, line in enumerate(lines[1:-1], start=2):
        fields = line.split("\t")
        if len(fields) != len(COLUMNS) + 1 or row_digest(fields[:-1]) != fields[-1]:
            raise InputError(f"{path}:{number}: row does not match its {ROW_DIGEST} (damaged or edited); {REBUILD}")
    table = pd.read_csv(io.StringIO(text), sep="\t", keep_default_na=True)
    return table.drop(columns=[ROW_DIGEST])


# What an ablation run never reads, so an override of it would change nothing (a whole section, or section.key):
# the scenes come parsed (--scenes), methods, seeds and datasets are options, a worker has one torch thread,
# and the evaluation has no drift, no recordings and --max-eval-peds.
NOT_READ = {
    "data": "the scenes come parsed from --scenes",
    "record": "an ablation writes no recordings",
    "report": "an ablation writes no report",
    "runner": "only `socialnav repro` reads it",
    "train.methods": "give --method",
    "train.seeds": "give --seed",
    "train.num_threads": "each worker has one torch thread",
    "eval.baselines": "give the methods with --method",
    "eval.drift_segments": "an ablation measures no drift",
    "eval.max_peds": "give --max-eval-peds",
}


def apply_overrides(params: Params, overrides: list[str]) -> Params:
    """``params`` with ``section.key=value`` overrides (values parsed as YAML), validated again. InputError for a
    key given twice, or one that no part of an ablation run reads (:data:`NOT_READ`)."""
    raw = params.model_dump(mode="json", by_alias=True)
    seen: set[str] = set()
    for item in overrides:
        key, sep, value = item.partition("=")
        if not sep or "." not in key:
            raise InputError(f"override {item!r}: expected section.key=value")
        if key in seen:
            raise InputError(f"override {item!r}: {key} is given twice in one variant (one value per key)")
        seen.add(key)
        for unread in (key.split(".")[0], ".".join(key.split(".")[:2])):
            if unread in NOT_READ:
                raise InputError(f"override {item!r}: an ablation run does not read {unread} "
                                 f"({NOT_READ[unread]}), so it would change nothing")
        *path, last = key.split(".")
        node = raw
        for part in path:
            if not isinstance(node.get(part), dict):
                raise InputError(f"override {item!r}: unknown section {part!r}")
            node = node[part]
        try:
            node[last] = parse_yaml(value, f"override {key}")
        except ConfigError as e:
            raise InputError(str(e)) from None
        if path == ["rl"] and last in ("gamma", "horizon_s") and node[last] is not None:
            node["horizon_s" if last == "gamma" else "gamma"] = None   # one discount replaces the other
    try:
        return Params.model_validate(raw)
    except ValidationError as e:   # name the overrides and the bad keys
        raise InputError(validation_message(f"overrides {overrides}"[:300], e)) from None


def _jobs(variants: list[tuple[str, str]], method: str, seed: int, scenes: str, work: str, datasets: list[str],
          max_eval_peds: int | None) -> list[dict]:
    """The variants ``[(params json, name)]`` of one shared run, in order (see :func:`run`)."""
    return [row for params_json, variant in variants
            for row in _job(params_json, variant, method, seed, scenes, work, datasets, max_eval_peds)]


def _job(params_json: str, variant: str, method: str, seed: int, scenes: str, work: str,
         datasets: list[str], max_eval_peds: int | None) -> list[dict]:
    import torch

    from socialnav.artifacts import MethodModels, ScenesFolder, TrainTimings
    from socialnav.demos.expert import expert_demonstrations
    from socialnav.eval.evaluate import evaluate_method
    from socialnav.methods import method_spec
    from socialnav.runs import build_trainer, chosen_demonstrations, feature_set_name, train_run
    from socialnav.selection.rules import best_row, rule

    torch.set_num_threads(1)
    params = Params.model_validate(json.loads(params_json))
    fs_name = feature_set_name(method)
    folder = ScenesFolder(Path(scenes), fps=params.data.fps)
    # The demonstrations are computed here, not read from the features stage: a variant may change what
    # they depend on (env.control_every, env.decide_on, features.tau, ...).
    parts = [folder.load(name) for name in params.train.scenes]
    experts = [expert_demonstrations(part, fs_name, params.env, params.features).first(params.train.max_peds)
               for part in parts]
    scene, expert = chosen_demonstrations(params, method, parts, experts)   # its demonstrations, as `train` does
    t0 = time.perf_counter()
    trainer = build_trainer(params, method, scene, expert, seed)
    # Runs are kept by what determines them, not by variant: variants that differ only in how a checkpoint is
    # selected or evaluated share their training (and a longer budget, irl.iterations ..., extends a run).
    run_dir = MethodModels(Path(work) / run_fingerprint(params, method, seed), method).run(seed)
    wall: dict[int, float] = {}
    with run_dir.lock():
        rows, resumed_from, _ = train_run(params, method, seed, trainer, run_dir, timings=wall)
    # The run's training time over its iterations 0 … its budget, whichever process ran them.
    iterations = iterations_of(params, method)
    timing = TrainTimings(run_dir.path.parent / f"{run_dir.path.name}.timings.json").add(
        wall, resumed_from=resumed_from, process_s=time.perf_counter() - t0, num_threads=1)["iterations_s"]
    train_s = sum(v for k, v in timing.items() if int(k) <= iterations)
    rows = [r for r in rows if r["iteration"] <= iterations]   # a shared run may be longer already
    best = best_row(rows, rule(method, params.train.select_by))
    cfg = params.eval.model_copy(update={"max_peds": max_eval_peds})
    result = []
    for dataset in datasets:
        episodes, _ = evaluate_method(method, dataset, folder.load_all(params.eval.datasets[dataset]),
                                      {seed: run_dir.checkpoint(best["iteration"])}, env=params.env,
                                      features=params.features, baselines=params.baselines, cfg=cfg,
                                      drift_segments=[], record_risk=method_spec(method).learns_reward,
                                      progress=False)
        result.append({"variant": variant, "method": method, "seed": seed, "dataset": dataset,
                       **{c: float(episodes[c].mean()) for c in (*COLUMNS[4:9], *COLUMNS[13:])},
                       "best_iteration": best["iteration"], "svf_diff": best["svf_diff"],
                       "train_goal_rate": best["goal_rate"], "train_s": train_s})
    return result


def _start_worker() -> None:
    """A worker: ends with this command (even a kill -9 of it), and leaves Ctrl-C to it."""
    end_with_parent()
    ignore_sigint()


def run(params_path: Path, variants: dict[str, list[str]], methods: list[str], seeds: list[int], scenes: Path,
        work: Path, out: Path, datasets: list[str], workers: int, max_eval_peds: int | None = None) -> pd.DataFrame:
    """Run every (variant, method, seed); append rows to ``out`` (TSV) as they finish and return them all."""
    try:
        base = load_params(params_path)
    except ConfigError as e:
        raise InputError(str(e)) from None
    for name in variants:             # a variant name is a word of the table: no tab or newline makes up rows
        try:
            check_name(name, "variant")
        except ValueError as e:
            raise InputError(str(e)) from None
    resolved = {name: apply_overrides(base, ov) for name, ov in variants.items()}   # fail before any work
    for name, p in resolved.items():
        unknown = [d for d in datasets if d not in p.eval.datasets]
        if unknown:
            raise InputError(f"variant {name}: unknown dataset(s) {unknown}; eval.datasets has {list(p.eval.datasets)}")
    # Variants whose training is the same (they differ in the budget, selection or evaluation only) share one
    # run folder: one worker takes them in order of their budget, extending the run as it goes.
    groups: dict[tuple, list[str]] = {}
    for name, p in resolved.items():
        for m in methods:
            for s in seeds:
                groups.setdefault((run_fingerprint(p, m, s), m, s), []).append(name)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not out.exists():
        out.write_text(HEADER + "\n")
    read_table(out)                   # rows are appended to a sound table only
    collected = []
    with ProcessPoolExecutor(max_workers=workers, initializer=_start_worker) as pool:
        futures = {}
        with sigint_blocked():        # the workers are forked here: they start with SIGINT blocked, then ignore it
            for (_, m, s), names in groups.items():
                names = sorted(names, key=lambda n: iterations_of(resolved[n], m))
                futures[pool.submit(_jobs, [(resolved[v].model_dump_json(by_alias=True), v) for v in names], m, s,
                                    str(scenes), str(work), datasets, max_eval_peds)] = (", ".join(names), m, s)
        for fut in as_completed(futures):
            v, m, s = futures[fut]
            rows = fut.result()
            collected += rows
            with open(out, "a") as f:
                for r in rows:
                    f.write(row_line(r))
                f.flush()
                os.fsync(f.fileno())
            for r in rows:
                print(f"{r['variant']:>16} {m:>18} seed {s} {r['dataset']:>12}: success {r['success']:.3f} collided "
                      f"{r['collided']:.3f} orient {r['orientation_change_deg']:.2f} (train {r['train_s']:.0f} s, "
                      f"best iter {r['best_iteration']})", flush=True)
    return pd.DataFrame(collected, columns=list(COLUMNS))


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Mean and standard deviation over seeds per (variant, method, dataset)."""
    g = table.groupby(["variant", "method", "dataset"], sort=False)
    agg = g[["success", "collided", "orientation_change_deg", "train_s"]].agg(["mean", "std"])
    agg[("seeds", "n")] = g.size()
    return agg


def markdown(table: pd.DataFrame, variants: list[str] | None = None) -> str:
    """docs/ablations.md's tables: per (variant, method), mean ± sd over seeds on each dataset, the learned
    reward's contrast (high- minus low-risk visited states, each seed's mean over the datasets; "—" without a learned
    reward) and train time."""
    order = variants or list(dict.fromkeys(table["variant"]))
    datasets = list(dict.fromkeys(table["dataset"]))
    head = ["variant", "method", "seeds"]
    for d in datasets:
        head += [f"{d} goal", f"{d} collided", f"{d} deg/step"]
    head += ["reward high − low risk", "train s/seed"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for v in order:
        for m in dict.fromkeys(table.loc[table["variant"] == v, "method"]):
            t = table[(table["variant"] == v) & (table["method"] == m)]
            cells = [v, m, str(t["seed"].nunique())]
            for d in datasets:
                td = t[t["dataset"] == d]
                for c in ("success", "collided", "orientation_change_deg"):
                    x = td[c].astype(float)
                    cells.append("—" if x.empty else (f"{x.mean():.3f} ± {x.std():.3f}" if len(x) > 1
                                                      else f"{x.mean():.3f}"))
            contrast = (t["reward_high_risk"].astype(float) - t["reward_low_risk"].astype(float)) \
                if {"reward_high_risk", "reward_low_risk"} <= set(t) else pd.Series(dtype=float)
            per_seed = contrast.groupby(t["seed"]).mean().dropna() if not contrast.empty else contrast
            cells.append("—" if per_seed.empty else (f"{per_seed.mean():+.4f} ± {per_seed.std():.4f}"
                                                     if len(per_seed) > 1 else f"{per_seed.mean():+.4f}"))
            cells.append(f"{t['train_s'].astype(float).mean():.0f}")
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def budget_figure(table: pd.DataFrame, variants: list[str] | None, dataset: str, out: Path) -> None:
    """Success on ``dataset`` against training time (mean over seeds, ± sd both ways), one line per method through
    its variants in order (e.g. 1x, 3x, 10x the budget)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    order = variants or list(dict.fromkeys(table["variant"]))
    t = table[(table["dataset"] == dataset) & table["variant"].isin(order)]
    if t.empty:
        raise InputError(f"no rows of {order} on {dataset} to draw")
    fig = Figure(figsize=(6.0, 4.0), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for method, rows in t.groupby("method", sort=False):
        g = rows.groupby("variant")[["train_s", "success"]].agg(["mean", "std"]).reindex(
            [v for v in order if v in set(rows["variant"])])
        ax.errorbar(g[("train_s", "mean")] / 60, g[("success", "mean")], xerr=g[("train_s", "std")] / 60,
                    yerr=g[("success", "std")], marker="o", capsize=3, label=method)
        for v, x, y in zip(g.index, g[("train_s", "mean")] / 60, g[("success", "mean")]):
            ax.annotate(v, (x, y), textcoords="offset points", xytext=(4, -10), fontsize=7)
    ax.set_xscale("log")
    ax.set_xlabel("training time per seed (min, one core; log scale)")
    ax.set_ylabel(f"success on {dataset} (mean ± sd over seeds)")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend()
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format="png", metadata={"Software": None})
