"""Assemble the report: report.md, figures/*.png, plots/*.csv (DVC plots) and metrics.json (DVC metrics).

:func:`build_report` writes everything into one folder (the caller makes that atomic). It reads
nothing itself: the inputs arrive as a :class:`ReportInputs` built from the artifacts by
:mod:`socialnav.report.results`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from socialnav.methods import scheduled_name
from socialnav.report import figures
from socialnav.report.claims import POTENTIAL_FIELD, paper_claims
from socialnav.report.markdown import (
    claims_section,
    recordings_section,
    setup_section,
    training_section,
)
from socialnav.report.recordings import KINDS, pick
from socialnav.report.results import EvalResult, Stat, Training
from socialnav.report.reward_probe import RewardProbe, probe_metrics, probe_table
from socialnav.report.summary import comparisons, summary_markdown
from socialnav.report.tables import (
    MOTION_METRICS,
    OUTCOME_METRICS,
    REWARD_METRICS,
    SHARED_METRICS,
    Metric,
    blame_table,
    drift_metrics,
    fmt,
    fmt_stat,
    markdown_table,
    result_table,
)


@dataclass(frozen=True)
class ReportInputs:
    methods: list[str]                         # table row order (learned first, then baselines)
    datasets: dict[str, list[str]]             # evaluation dataset -> pooled scenes
    segments: list[int]                        # drift S_T (frames)
    results: dict[tuple[str, str], EvalResult]
    training: Training
    recordings: pd.DataFrame                   # recordings index rows with a 'path' column
    scenes: dict[str, dict]                    # scene -> <scene>.json
    train_scenes: list[str]
    seeds: list[int]
    params_hash: str
    git_commit: str | None
    versions: dict[str, str]
    confidence: float = 0.95
    report_confidence: float = 0.95
    recordings_per_kind: int = 3
    control_every: int = 1                     # env.control_every: frames per learned-policy decision
    fps: float = 25.0                          # data.fps
    crowd: str = "replay"                      # eval.crowd: the main evaluation's crowd
    compared: dict[tuple[str, str, str], EvalResult] = field(default_factory=dict)   # (crowd, method, dataset)
    reward_probe: RewardProbe | None = None    # the learned rewards on the demonstrations (data/reward_probe.json)

    def result(self, method: str, dataset: str) -> EvalResult | None:
        return self.results.get((method, dataset))

    def mean(self, method: str, dataset: str, metric: str) -> float | None:
        r = self.result(method, dataset)
        return None if r is None else r.mean(metric)

    def stats(self, dataset: str, metric: str) -> dict[str, Stat | None]:
        return {m: (r.stat(metric) if (r := self.result(m, dataset)) else None) for m in self.methods}

    def compared_crowds(self, dataset: str) -> list[str]:
        """The other crowds (``eval.compare_crowds``) with at least one comparison on ``dataset``, sorted."""
        return sorted({c for c, _, d in self.compared if d == dataset})

    def datasets_run(self) -> list[str]:
        return [d for d in self.datasets if any(self.result(m, d) for m in self.methods)]


def metrics_json(inp: ReportInputs) -> dict:
    """``{dataset: {method: {metric: mean}}}`` of every finite mean in the eval metrics.json files."""
    out: dict = {}
    for dataset in inp.datasets:
        for method in inp.methods:
            r = inp.result(method, dataset)
            if r is None:
                continue
            means: dict[str, float | dict[str, float]] = {"n_episodes": r.n_episodes}
            for name in r.metrics:
                v = r.mean(name)
                if v is not None and math.isfinite(v):
                    means[name] = v
            for crowd in inp.compared_crowds(dataset):     # the other crowds' outcomes, under crowd_<crowd>
                if (c := inp.compared.get((crowd, method, dataset))) is not None:
                    means[f"crowd_{crowd}"] = {k: v for k in c.metrics if (v := c.mean(k)) is not None
                                               and math.isfinite(v)}
            out.setdefault(dataset, {})[method] = means
    probed = probe_metrics(inp.reward_probe) if inp.reward_probe is not None else {}
    for dataset, by_method in probed.items():
        for method, values in by_method.items():
            if dataset in out and method in out[dataset] and values:
                out[dataset][method]["reward_on_demonstrations"] = values
    return out


def protocol_table(inp: ReportInputs, dataset: str) -> str | None:
    """Per method with a comparison on ``dataset``: success and collided under the main crowd and each other one,
    their differences and who caused the collisions under both; None when no method has a comparison."""
    crowds = inp.compared_crowds(dataset)
    if not crowds:
        return None
    header = ["Method", "Crowd", "Success", "Δ success", "Collided", "Δ collided", "by agent", "by pedestrian"]
    body = []
    for method in inp.methods:
        main = inp.result(method, dataset)
        others = [(c, inp.compared.get((c, method, dataset))) for c in crowds]
        if main is None or all(r is None for _, r in others):
            continue
        body.append([method, inp.crowd, fmt_stat(main.stat("success")), "", fmt_stat(main.stat("collided")), "",
                     fmt(main.mean("collided_by_agent")), fmt(main.mean("collided_by_pedestrian"))])
        for crowd, r in others:
            if r is None:
                body.append(["", crowd, "not run", "", "not run", "", "", ""])
                continue
            d_success = _delta(r.mean("success"), main.mean("success"))
            d_collided = _delta(r.mean("collided"), main.mean("collided"))
            body.append(["", crowd, fmt_stat(r.stat("success")), fmt(d_success, signed=True),
                         fmt_stat(r.stat("collided")), fmt(d_collided, signed=True),
                         fmt(r.mean("collided_by_agent")), fmt(r.mean("collided_by_pedestrian"))])
    return markdown_table(header, body) if body else None


def _delta(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None else a - b


def drift_table(inp: ReportInputs) -> pd.DataFrame:
    rows = []
    for dataset in inp.datasets:
        for method in inp.methods:
            for s in inp.segments:
                r = inp.result(method, dataset)
                st = r.stat(f"drift_{s}") if r else None
                if st is not None:
                    rows.append({"method": method, "dataset": dataset, "segment_frames": s, "drift_m": st.mean,
                                 "lo": st.lo, "hi": st.hi})
    return pd.DataFrame(rows, columns=["method", "dataset", "segment_frames", "drift_m", "lo", "hi"])


def training_table(training: Training) -> pd.DataFrame:
    cols = ["method", "seed", "iteration", "svf_diff"]
    h = training.history
    return h[cols].sort_values(["method", "seed", "iteration"], kind="stable") if not h.empty else \
        pd.DataFrame(columns=cols)


def _results_section(inp: ReportInputs, figs: dict[str, dict[str, str]]) -> str:
    conf = f"{round(100 * inp.confidence)}%"
    out = ["## Results", "",
           f"Mean and {conf} confidence interval as `mean [lo, hi]`. A learned method evaluated with several seeds "
           "has the seed as its unit (column CI: `t over k seeds`): the mean of its seeds' means, the t interval of "
           f"that mean over the seeds and, as `⟨lo, hi⟩`, the {conf} prediction interval, where the mean of k new "
           "seeds (or of these seeds trained on another processor) should fall; both clipped to a metric's range "
           "([0, 1] for a rate). A deterministic baseline's interval is the bootstrap across its episodes "
           "(`bootstrap`). One deterministic episode per pedestrian, "
           "collisions counted but not terminating (docs/method.md §6). `ground_truth` replays the demonstrations "
           "and is the reference row. Methods without results read *not run*."]
    held_out = [d for d in inp.datasets_run() if not set(inp.datasets[d]) <= set(inp.train_scenes)]
    lines = comparisons(inp, held_out)
    if lines:
        out += ["", "The comparisons that say which part limits the paper's method (success, then collided, on the "
                "held-out datasets):", "", *lines]
    drift_cols = drift_metrics(inp.segments)
    drift_acc_cols = tuple(Metric(f"drift_acc_{s}", f"S_T={s}", "m") for s in inp.segments)
    for dataset, scenes in inp.datasets.items():
        rows = {m: inp.result(m, dataset) for m in inp.methods}
        out += ["", f"### {dataset}", "", f"Scenes: {', '.join(scenes)}."]
        if not any(rows.values()):
            out += ["", f"Not run: no method has results on {dataset}."]
            continue
        missing = [m for m, r in rows.items() if r is None]
        if missing:
            out += ["", f"Not run on {dataset}: {', '.join(missing)}."]
        out += ["", "**Outcomes** (rates are fractions of episodes)", "",
                result_table(rows, OUTCOME_METRICS, with_counts=True),
                "", "**Motion and comfort**", "", result_table(rows, MOTION_METRICS)]
        blame = blame_table(rows)
        if blame is not None:
            out += ["", "**Who caused the collisions** (docs/method.md §6): the episodes with at least one contact "
                    "the agent caused (it moved at ≥ 0.1 m/s and closed on the pedestrian at least as fast as the "
                    "pedestrian closed on it, at the contact's first frame), and those with one a pedestrian "
                    "caused; an episode can have both. The replayed pedestrians cannot see the agent, so the "
                    "pedestrians' part is what the replay does to any method; `ground_truth`'s is the floor the "
                    "data sets.", "", blame]
        protocols = protocol_table(inp, dataset)
        if protocols is not None:
            out += ["", f"**Both protocols** (docs/method.md §6 \"Reactive crowd\"): each method evaluated against "
                    f"the {inp.crowd} crowd (the tables above) and again against the "
                    f"{', '.join(inp.compared_crowds(dataset))} one (outcomes only; training always replays; a "
                    "reactive crowd steps round the agent). Δ is the second minus the first; a policy that counts "
                    "on pedestrians who cannot see it gains goals and loses collisions when they can.", "",
                    protocols]
        if any(r is not None and r.stat("spl") is not None for r in rows.values()):
            out += ["", "**Shared metrics** (docs/method.md §6; SPL: Anderson et al. 2018; Col-II: TrajNet++, "
                    "centre distance ≤ 0.2 m to a replayed neighbour; time to collision at constant velocities, "
                    "over the episodes ever on a collision course; jerk: Francis et al. 2023; ADE/FDE over "
                    "windows of 12 samples at 2.5 Hz against the replaced human, who is the agent's goal 4.8 s "
                    "ahead, so not a forecaster's figure)", "",
                    result_table(rows, SHARED_METRICS)]
        out += ["", "**Drift** (Eq. 7: mean over segments of the mean agent–ground-truth distance)", "",
                result_table(rows, drift_cols),
                "", "**Accumulated drift** (sum over segments of Eq. 7)", "", result_table(rows, drift_acc_cols)]
        rewarded = {m: r for m, r in rows.items() if r is not None and r.stat("reward_high_risk") is not None}
        if rewarded:
            out += ["", "**What the learned reward says about risk**: the mean learned reward R(s) of the states "
                    "the agent visited with at least one high-risk bin against those without (risk features, "
                    "docs/method.md §3). A reward that teaches avoidance is lower at high risk.", "",
                    result_table(rewarded, REWARD_METRICS)]
        probed = probe_table(inp.reward_probe, inp.methods, dataset) if inp.reward_probe is not None else None
        if probed is not None:
            out += ["", "**The learned reward on the demonstrations** (`reward_probe`): every method's R on the same "
                    "states, the humans' own, without terminal ones: those with a pedestrian on course to contact "
                    "within 1 s in some sector (the `risk_ttc` features' time to contact) against those with no "
                    "course to contact within 4 s, per seed (mean ± sd across seeds; \"in R's sd\": each seed's "
                    "contrast over its R's spread on these states). \"at < 1 s\": lower or higher beyond the seeds' "
                    "spread. The last contrast is φ_R's high-risk bins against none, on the same states.", "",
                    probed]
        f = figs.get(dataset, {})
        if "outcome" in f:
            out += ["", f"![{dataset}: goal reaching and collisions]({f['outcome']})", "",
                    f"*{dataset}, cf. paper Fig. 4/6: goal-reaching rate (goal reached with no collision), collision "
                    f"rate (episodes with at least one contact) and collision events per episode, per method; "
                    f"error bars are {conf} CIs.*"]
        if "orientation" in f:
            out += ["", f"![{dataset}: orientation change]({f['orientation']})", "",
                    f"*{dataset}, cf. paper Fig. 5/7: normalised change in orientation, Σ|Δheading| / steps in "
                    f"degrees per step (lower is smoother), per method; error bars are {conf} CIs.*"]
        if "drift" in f:
            out += ["", f"![{dataset}: drift vs S_T]({f['drift']})", "",
                    f"*{dataset}, cf. paper Fig. 8/9: drift (mean distance in metres between the agent and the "
                    f"ground truth over segments of S_T frames, the agent reset to the ground truth at each "
                    f"segment start) against S_T, one line per method; error bars are {conf} CIs.*"]
    return "\n".join(out)


def _figures(inp: ReportInputs, fig_dir: Path) -> dict[str, dict[str, str]]:
    """Draw every figure into ``fig_dir``; returns ``{dataset: {kind: relative link}}`` (+ ``"training"``)."""
    links: dict[str, dict[str, str]] = {}
    for dataset in inp.datasets_run():
        f = links.setdefault(dataset, {})
        figures.outcome_figure(fig_dir / f"outcomes_{dataset}.png", dataset, [
            ("Goal-reaching rate", "fraction of episodes", inp.stats(dataset, "success")),
            ("Collision rate", "fraction of episodes with ≥ 1 collision", inp.stats(dataset, "collided")),
            ("Collisions per episode", "collision events / episode", inp.stats(dataset, "collisions")),
        ])
        f["outcome"] = f"figures/outcomes_{dataset}.png"
        figures.orientation_figure(fig_dir / f"orientation_{dataset}.png", dataset,
                                   inp.stats(dataset, "orientation_change_deg"))
        f["orientation"] = f"figures/orientation_{dataset}.png"
        curves = {m: [inp.stats(dataset, f"drift_{s}")[m] for s in inp.segments] for m in inp.methods}
        figures.drift_figure(fig_dir / f"drift_{dataset}.png", dataset, inp.segments, curves)
        f["drift"] = f"figures/drift_{dataset}.png"
    history = inp.training.history
    if not history.empty and history["svf_diff"].notna().any():
        figures.training_figure(fig_dir / "training_svf.png", inp.training.history, inp.training.selected)
        links["training"] = {"svf": "figures/training_svf.png"}
        if "goal_rate" in history and history["goal_rate"].notna().any():
            figures.training_figure(fig_dir / "training_goal.png", history, inp.training.selected, "goal_rate")
            links["training"]["goal"] = "figures/training_goal.png"
    return links


def build_report(inp: ReportInputs, out: Path, report_dir: Path) -> Path:
    """Write report.md, figures/, plots/ and metrics.json into ``out``.

    ``report_dir`` is where report.md will finally live, so links to the recordings are relative to it.
    """
    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    (out / "plots").mkdir(parents=True, exist_ok=True)
    figs = _figures(inp, out / "figures")
    drift_table(inp).to_csv(out / "plots" / "drift.csv", index=False)
    training_table(inp.training).to_csv(out / "plots" / "training.csv", index=False)
    (out / "metrics.json").write_text(json.dumps(metrics_json(inp), indent=2) + "\n")
    held_out = [d for d in inp.datasets if not set(inp.datasets[d]) <= set(inp.train_scenes)]
    run = inp.datasets_run()
    (out / "summary.md").write_text(summary_markdown(inp, [d for d in held_out if d in run]))

    picks = {}
    for dataset in inp.datasets:
        idx = inp.recordings[inp.recordings["dataset"] == dataset] if not inp.recordings.empty else inp.recordings
        picks[dataset] = {kind: pick(idx, kind, inp.recordings_per_kind) for kind in KINDS}
    same_rate = scheduled_name(POTENTIAL_FIELD, inp.control_every)
    claims = paper_claims(inp.mean, inp.segments, same_rate=same_rate if same_rate in inp.methods else None)
    not_run = [f"{m} on {d}" for d in inp.datasets for m in inp.methods if inp.result(m, d) is None]
    parts = [
        "# socialnav report",
        "",
        "Goal-conditioned, risk-based deep MaxEnt IRL for social navigation (Konar, Baghi & Dudek, RA-L 2021), "
        "reproduced as a DVC pipeline. Generated by `socialnav report`; do not edit by hand.",
        "",
        "Sections: " + ", ".join(f"[{s}](#{s.lower().replace(' ', '-').replace(chr(39), '')})"
                                 for s in ("Setup", "Results", "The paper's claims", "Training", "Recordings")),
        "",
        setup_section(params_hash=inp.params_hash, git_commit=inp.git_commit, versions=inp.versions,
                      seeds=inp.seeds, train_scenes=inp.train_scenes, datasets=inp.datasets, scenes=inp.scenes,
                      confidence=inp.confidence, report_confidence=inp.report_confidence,
                      control_every=inp.control_every, fps=inp.fps),
        "",
        _results_section(inp, figs),
        "",
        claims_section(claims),
        "",
        training_section(inp.training, figs.get("training", {}).get("svf"), inp.methods,
                         figs.get("training", {}).get("goal")),
        "",
        recordings_section(picks, report_dir, inp.recordings_per_kind),
        "",
        "## Not run",
        "",
        ("Every configured method was evaluated on every dataset." if not not_run
         else "No results for: " + ", ".join(not_run) + "."),
        "",
    ]
    (out / "report.md").write_text("\n".join(parts))
    return out / "report.md"
