"""The sections of report.md: plain GitHub markdown (tables, relative image and file links, nothing else)."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

from socialnav.report.claims import Claim
from socialnav.report.recordings import KINDS
from socialnav.report.results import Training
from socialnav.report.tables import fmt, markdown_table

SECTIONS = ("Setup", "Results", "The paper's claims", "Training", "Recordings")

FEATURE_NOTE = (
    "**Expert features (docs/method.md §3).** Measured against the authors' published expert feature files for "
    "students003, those files are reproduced exactly only if the expert's heading is held at 0: the "
    "demonstrations' risk sectors were fixed to the screen while the agent's turned with its heading, a "
    "mismatch inside the paper's own training data. This project computes expert and agent features with "
    "the same function of the same quantities (the expert's heading is its direction of motion), so its "
    "numbers are not expected to match the paper's figures exactly.")
PF_NOTE = (
    "**Potential field (docs/method.md §5).** The authors' potential field encoded 6 headings for a 7-heading "
    "action table and so never drove straight; its poor smoothness in the paper is an artefact. This "
    "project's potential field drives straight in an empty scene, so claims (c.3) and (d.c.3) compare "
    "against a fair baseline.")


def link(target: Path, report_dir: Path) -> str:
    """``target`` relative to the folder of report.md, with forward slashes (GitHub links)."""
    return Path(os.path.relpath(Path(target).resolve(), Path(report_dir).resolve())).as_posix()


def source(meta: dict) -> str:
    """The provenance of a parsed scene: format, annotation rate and whether its file is pinned."""
    fmt = meta.get("format", "vsp")
    rate = f", {meta['annotation_hz']:g} Hz rows" if meta.get("annotation_hz") else ""
    pin = "" if meta.get("pinned", True) else ", unpinned"
    return f"{fmt}{rate}{pin}"


def setup_section(*, params_hash: str, git_commit: str | None, versions: dict[str, str], seeds: list[int],
                  train_scenes: list[str], datasets: dict[str, list[str]], scenes: dict[str, dict],
                  confidence: float, report_confidence: float, control_every: int = 1, fps: float = 25.0) -> str:
    out = ["## Setup", ""]
    out.append(markdown_table(["Item", "Value"], [
        ["params hash (socialnav.config.params_hash)", f"`{params_hash}`"],
        ["git commit", f"`{git_commit}`" if git_commit else "unavailable"],
        ["training scene(s) (train.scenes)", " + ".join(train_scenes)],
        ["training seeds (train.seeds)", ", ".join(map(str, seeds))],
        ["evaluation datasets", "; ".join(f"{d} = {' + '.join(s)}" for d, s in datasets.items())],
        ["confidence level", f"{confidence:g} (eval.confidence)"],
        ["learned policies decide", f"every {control_every} frame(s) = {fps / control_every:g} Hz "
         "(env.control_every; the paper: every frame, 25 Hz); baselines decide every frame"],
    ]))
    if abs(report_confidence - confidence) > 1e-12:
        out += ["", f"Note: report.confidence is {report_confidence:g}, but the intervals come from the "
                f"evaluate stage at eval.confidence = {confidence:g}."]
    out += ["", "### Data", ""]
    roles: dict[str, list[str]] = {name: ["training"] for name in train_scenes}
    for d, names in datasets.items():
        for s in names:
            roles.setdefault(s, []).append(f"eval: {d}")
    rows = []
    for name, role in roles.items():
        meta = scenes.get(name)
        if meta is None:
            rows.append([name, ", ".join(role), "not parsed", "", "", "", "", ""])
            continue
        lf, lp = meta.get("length_frames") or {}, meta.get("length_paper") or {}
        conc = meta.get("concurrency") or {}

        def rng(d: dict) -> str:
            return f"{d['min']}–{d['max']} (mean {d['mean']:.1f})" if {"min", "max", "mean"} <= set(d) else "—"

        rows.append([name, ", ".join(role), source(meta), str(meta.get("n_pedestrians", "—")), rng(lf), rng(lp),
                     str(conc.get("peak", "—")), f"`{str(meta.get('sha256', ''))[:12]}`"])
    out.append(markdown_table(["Scene", "Role", "Source", "Pedestrians", "Length (frames present)",
                               "Length (paper convention, last−first−1)", "Peak on screen", "sha256"], rows))
    out += ["", "Scenes at 25 fps in metres (docs/method.md §1). The paper's students001 lengths are about 1.54× "
            "what the annotation file gives; the table shows this project's.", "", "### Software", ""]
    out.append(markdown_table(["Package", "Version"], [[k, v] for k, v in versions.items()]))
    return "\n".join(out)


DEFAULT_RECORDINGS = Path("data/recordings")


def view_command(row: pd.Series) -> str:
    """The ``socialnav view`` command that opens one recordings-index row (``path``: its file,
    ``<recordings>/<method>/<dataset>/<file>``)."""
    cmd = f"socialnav view --dataset {row['dataset']} --ped {int(row['ped_id'])} --method {row['method']}"
    if "seed" in row and pd.notna(row["seed"]):
        cmd += f" --seed {int(row['seed'])}"
    if "scene" in row and pd.notna(row["scene"]) and str(row["scene"]) != str(row["dataset"]):
        cmd += f" --scene {row['scene']}"
    root = Path(row["path"]).parents[2]
    if root.resolve() != DEFAULT_RECORDINGS.resolve():
        cmd += f" --recordings {root.as_posix()}"
    return cmd


def recordings_section(picks: dict[str, dict[str, tuple[pd.DataFrame, str]]], report_dir: Path, n: int) -> str:
    """``picks[dataset][kind] = (rows, ranking column)``; rows carry ``path`` (the .rrd file)."""
    out = ["## Recordings", "",
           f"The most informative Rerun recordings among those the evaluate stage wrote ({n} per kind and "
           "dataset; every evaluated episode has one). Open one with the `socialnav view` command shown: the "
           "viewer (bound to 127.0.0.1) shows the episode in its crowd (the scene layer). Drop `--method` to "
           "overlay every method on the same pedestrian, or repeat it to choose; `--print` prints the "
           "`rerun` command instead."]
    if not any(len(rows) for kinds in picks.values() for rows, _ in kinds.values()):
        out += ["", "No recordings index found (data/recordings/<method>/<dataset>/index.parquet): none linked."]
        return "\n".join(out)
    for dataset, kinds in picks.items():
        out += ["", f"### {dataset}"]
        for kind, (rows, col) in kinds.items():
            out += ["", f"**{KINDS[kind]}**", ""]
            if rows.empty:
                out.append("none in the recordings of this dataset.")
                continue
            table = []
            for _, r in rows.iterrows():
                value = r[col] if col else ""
                value = fmt(float(value)) if isinstance(value, float) else str(value)
                rel = link(r["path"], report_dir)
                table.append([str(r["method"]), str(r.get("seed", "")), str(r.get("scene", "")),
                              str(r.get("ped_id", "")), str(r.get("outcome", "")), f"{col} = {value}",
                              f"[{Path(r['file']).name}]({rel})", f"`{view_command(r)}`"])
            out.append(markdown_table(["Method", "Seed", "Scene", "Pedestrian", "Outcome", "Ranked by",
                                       "Recording", "Open"], table))
    return "\n".join(out)


def training_section(training: Training, figure: str | None, methods: list[str], goal_figure: str | None = None) -> str:
    out = ["## Training", ""]
    h = training.history
    if h.empty:
        out.append("No training history found (data/models/<method>/seeds/seed_<k>/history.tsv).")
        return "\n".join(out)
    if figure:
        out += [f"![SVF difference per iteration]({figure})", "",
                "*SVF difference ‖μ_D − μ_π‖₁ between the expert's and the policy's state visitation "
                "frequencies after each IRL iteration, one line per seed, one panel per learned method; the "
                "star marks the checkpoint `select` kept (train.select_by; by default the smallest SVF difference, "
                "Sec. V-B).*", ""]
    if goal_figure:
        out += [f"![Training goal rate per iteration]({goal_figure})", "",
                "*Goal rate of the greedy policy's SVF rollout from every training pedestrian after each IRL "
                "iteration (collisions end these episodes), one line per seed.*", ""]
    rows = []
    for method in methods:
        mh = h[h["method"] == method]
        for seed, g in mh.groupby("seed", sort=True):
            g = g.sort_values("iteration")
            it = training.selected.get(method, {}).get(int(seed))
            at = g.loc[g["iteration"] == it, "svf_diff"]
            best = "yes" if training.best_seed.get(method) == int(seed) else ""
            goal = g.loc[g["iteration"] == it, "goal_rate"] if "goal_rate" in g else at.iloc[:0]
            rows.append([method, str(seed), str(len(g)), "—" if it is None else str(it),
                         fmt(float(at.iloc[0])) if len(at) else "—", fmt(float(g["svf_diff"].iloc[-1])),
                         fmt(float(goal.iloc[0])) if len(goal) else "—", best])
    out.append(markdown_table(["Method", "Seed", "Iterations", "Selected iteration", "SVF diff (selected)",
                               "SVF diff (last)", "Training goal rate (selected)", "Best seed"], rows))
    return "\n".join(out)


def claims_section(claims: list[Claim]) -> str:
    out = ["## The paper's claims", "",
           "Each claim of the paper (docs/method.md §7) next to this run's measured means (the numbers in the tables "
           "above). Goal-reaching rate = reached the goal with no collision.", ""]
    out.append(markdown_table(["#", "Paper", "Dataset", "This run", "Verdict"],
                              [[c.id, c.paper, c.dataset, c.measured, c.verdict] for c in claims]))
    out += ["", FEATURE_NOTE, "", PF_NOTE]
    return "\n".join(out)
