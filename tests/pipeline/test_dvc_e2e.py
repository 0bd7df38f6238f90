"""End to end: `dvc repro` of the whole DAG on a tiny params set, in a copy of the repo.

Checks every stage's outputs exist and agree with each other (the report's numbers equal
the evaluation metrics), that a second `dvc repro` does nothing, that changing an `eval`
param reruns only the evaluation and report stages, and that registering a new scene with a
dataset of its own trains nothing again and evaluates only that dataset.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from socialnav import floatpath
from socialnav.config import Params, ucy_registry

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent

TINY = {
    "data": {"scenes": {n: s.model_dump() for n, s in ucy_registry().items() if n in ("students003", "students001")}},
    "features": {"sets": ["risk"], "scenes": ["students003"]},
    "irl": {"iterations": 2, "rl_updates_per_iter": 2},
    "rl": {"n_steps": 4},
    "train": {"methods": ["irl_risk"], "seeds": [0], "max_peds": 6},
    "eval": {"datasets": {"students001": ["students001"]}, "baselines": ["potential_field", "ground_truth"],
             "max_peds": 4, "bootstrap": 50, "drift_segments": [10, 25]},
    "record": {"episodes": "sample", "per_dataset": 2},
    # `dvc repro` runs the benchmark's stages too: here one fold with no training (the benchmark end to end:
    # tests/pipeline/test_benchmark_e2e.py).
    "benchmark": {"folds": {"f1": {"test": ["students001"], "train": ["students003"]}}, "methods": [],
                  "baselines": ["ground_truth"], "seeds": [0]},
}
BENCH_STAGES = {"bench_dataset@f1", "bench_method_params@f1", "bench_evaluate_baseline@f1-ground_truth",
                "bench_compare_baseline@f1-ground_truth-reactive", "bench_report"}


# The results table of the tiny run's reports/summary.md (what `socialnav readme` copies into README): a fresh clone
# gives these rows byte for byte on both processor classes measured, an Intel Xeon (AVX-512) and an AMD EPYC (AVX2),
# on the portable float path (socialnav.floatpath: training bytes differ between the two, these rounded rows do not).
# They move when training, selection or evaluation move: re-pin them with the regression digests, saying why.
TINY_TABLE = [
    "| `irl_risk` | 0.000 [0.000, 0.000] | 0.750 [0.500, 1.000] | 3.90 [2.30, 5.44] |",
    "| `potential_field` | 0.750 | 0.250 | 4.39 |",
    "| `ground_truth` | 1.000 | 0.000 | 0.22 |",
]


def _tiny_params() -> dict:
    raw = Params().model_dump(mode="json", by_alias=True)
    for section, values in TINY.items():
        raw[section].update(values)
    Params.model_validate(raw)  # the tiny set must itself be valid
    return raw


def _run(cmd: list[str], cwd: Path) -> str:
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed ({proc.returncode}):\n"
                             f"{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}")
    return proc.stdout + proc.stderr


def _ran(output: str) -> set[str]:
    return set(re.findall(r"Running stage '([^']+)'", output))


def copy_repo(root: Path, params: dict, mirror: Path) -> Path:
    """A git repository at ``root`` holding this checkout's files (no data, no reports) with ``params`` as its
    params.yaml; skips the test without dvc."""
    if shutil.which("dvc", path=str(BIN)) is None:
        pytest.skip("dvc not installed next to the test interpreter")
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=REPO, capture_output=True,
                           text=True, check=True).stdout.split()
    for f in files:
        src = REPO / f
        if src.is_file() and not f.startswith(("data/", "reports/")):
            (root / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, root / f)
    (root / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    (root / "dvc.lock").unlink(missing_ok=True)
    _run(["git", "init", "-q"], root)
    _run(["git", "-c", "user.email=t@t", "-c", "user.name=t", "add", "-A"], root)
    _run(["git", "-c", "user.email=t@t", "-c", "user.name=t", "commit", "-qm", "tiny"], root)
    os.environ["SOCIALNAV_DATA_MIRROR"] = str(mirror)
    return root


@pytest.fixture(scope="module")
def tiny_repo(tmp_path_factory, mirror) -> Path:
    return copy_repo(tmp_path_factory.mktemp("repo"), _tiny_params(), mirror)


@pytest.mark.slow
def test_full_dag_tiny(tiny_repo: Path):
    root = tiny_repo
    out = _run(["dvc", "repro"], root)
    ran = _ran(out)
    for stage in ("fetch", "parse", "dataset@students001", "features@risk", "train@irl_risk-0", "select@irl_risk",
                  "evaluate_learned@irl_risk-students001", "evaluate_baseline@potential_field-students001",
                  "evaluate_baseline@ground_truth-students001", "method_params",
                  "compare_learned@irl_risk-students001-reactive",
                  "compare_baseline@ground_truth-students001-reactive", "reward_probe", "report", *BENCH_STAGES):
        assert stage in ran, f"stage {stage} did not run; ran {sorted(ran)}"

    table = [ln for ln in (root / "reports/summary.md").read_text().splitlines() if ln.startswith("| `")]
    if floatpath.mode() == "portable" and floatpath.applies():
        assert table == TINY_TABLE, "\n".join(table)

    # Every stage's outputs exist and are consistent.
    assert sorted(p.name for p in (root / "data/raw").iterdir()) == ["students001.vsp", "students003.vsp"]
    meta = json.loads((root / "data/scenes/students003.json").read_text())
    assert meta["n_pedestrians"] == 430
    assert (root / "data/features/risk/students003.npz").exists()
    run_dir = root / "data/models/irl_risk/seeds/seed_0"
    hist = pd.read_csv(run_dir / "history.tsv", sep="\t")
    assert len(hist) >= 2 and hist["svf_diff"].between(0, 2).all()
    sel = json.loads((root / "data/models/irl_risk/selected.json").read_text())
    best = sel["seeds"]["0"]
    assert best["svf_diff"] == pytest.approx(hist["svf_diff"].min())
    assert set(best) == {"iteration", "svf_diff", "goal_rate", "checkpoint_sha256", "fingerprint"}   # not paths
    assert (run_dir / "checkpoints" / f"iter_{best['iteration']}.pt").exists()

    for method in ("irl_risk", "potential_field", "ground_truth"):
        ev = root / "data/eval" / method / "students001"
        episodes = pd.read_parquet(ev / "episodes.parquet")
        metrics = json.loads((ev / "metrics.json").read_text())
        assert len(episodes) == 4 and metrics["n_episodes"] == 4
        assert metrics["metrics"]["success"]["mean"] == pytest.approx(episodes["success"].mean())
        rec = root / "data/recordings" / method / "students001"
        index = pd.read_parquet(rec / "index.parquet")
        assert len(index) >= 2 and all((rec / f).exists() for f in index["file"])
    gt = json.loads((root / "data/eval/ground_truth/students001/metrics.json").read_text())["metrics"]
    assert gt["success"]["mean"] == 1.0 and gt["drift_10"]["mean"] == pytest.approx(0.0, abs=1e-6)

    report = (root / "reports/report.md").read_text()
    summary = json.loads((root / "reports/metrics.json").read_text())
    for method in ("irl_risk", "potential_field", "ground_truth"):
        ev = json.loads((root / "data/eval" / method / "students001/metrics.json").read_text())["metrics"]
        assert method in report
        got = summary["students001"][method]["success"]
        got = got["mean"] if isinstance(got, dict) else got
        assert got == pytest.approx(ev["success"]["mean"])
    assert list((root / "reports/figures").glob("*.png"))
    # Each method against the reactive crowd too (eval.compare_crowds' default), set beside the replay.
    reactive = json.loads((root / "data/eval/irl_risk/students001/crowd_reactive/metrics.json").read_text())
    assert summary["students001"]["irl_risk"]["crowd_reactive"]["success"] == reactive["metrics"]["success"]["mean"]
    assert "**Both protocols**" in report and "drift_10" not in reactive["metrics"]
    assert "<script" not in report and "cdn" not in report.lower()
    # The learned reward on the demonstrations of the pedestrians evaluated (eval.max_peds: 4), in the report.
    probe = json.loads((root / "data/reward_probe.json").read_text())
    entry = probe["methods"]["irl_risk"]["datasets"]["students001"]
    assert set(probe["methods"]) == {"irl_risk"} and entry["n"]["ttc_soon"] > 0 and entry["n"]["ttc_clear"] > 0
    seed = entry["seeds"]["0"]
    assert summary["students001"]["irl_risk"]["reward_on_demonstrations"]["ttc_contrast"] == pytest.approx(
        seed["ttc_soon"] - seed["ttc_clear"])
    assert "**The learned reward on the demonstrations**" in report

    # Nothing changed: nothing reruns.
    again = _run(["dvc", "repro"], root)
    assert not _ran(again), f"second repro reran {_ran(again)}"

    # An eval param reruns only evaluation and the report.
    raw = yaml.safe_load((root / "params.yaml").read_text())
    raw["eval"]["personal"] = 1.0
    (root / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    changed = _ran(_run(["dvc", "repro"], root))
    assert changed == {"validate", "evaluate_learned@irl_risk-students001",
                       "evaluate_baseline@potential_field-students001", "evaluate_baseline@ground_truth-students001",
                       "compare_learned@irl_risk-students001-reactive",
                       "compare_baseline@potential_field-students001-reactive",
                       "compare_baseline@ground_truth-students001-reactive", "report",
                       "bench_evaluate_baseline@f1-ground_truth", "bench_compare_baseline@f1-ground_truth-reactive",
                       "bench_report"}, changed

    # Another trainer's param (GAIL's; this run trains irl_risk only) reruns the stage that writes each method's
    # values, whose irl_risk file keeps its bytes: no train stage reruns.
    raw["gail"]["disc_lr"] = 0.02
    (root / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    changed = _ran(_run(["dvc", "repro"], root))
    assert changed == {"validate", "method_params", "report", "bench_method_params@f1"}, changed

    # A data param: parse is out of date, fetch is not (the report lists every section for its
    # params hash), and `dvc repro parse` runs parse alone.
    raw["data"]["interpolation"] = "pchip"
    (root / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    status = _run(["dvc", "status", "--json"], root)
    stale = set(json.loads(status[status.index("{"):]))
    assert stale == {"validate", "parse", "report"}, stale
    assert _ran(_run(["dvc", "repro", "--single-item", "parse"], root)) == {"parse"}
    assert not _ran(_run(["dvc", "repro", "--single-item", "parse"], root))

    # The value put back: parse gives the bytes every later stage was built from, so none of them reruns (DVC may
    # even take validate, parse and the report from its run cache, running nothing).
    raw["data"]["interpolation"] = "linear"
    (root / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    assert _ran(_run(["dvc", "repro"], root)) <= {"validate", "parse", "report"}
    assert "Data and pipelines are up to date" in _run(["dvc", "status"], root)

    # A new scene from another format, with a dataset of its own: fetch, parse and the stages that
    # read every scene rerun, but their outputs for the old scenes are byte-identical, so nothing is
    # trained again and only the new dataset is evaluated.
    raw["data"]["scenes"]["s1_sgan"] = {"format": "social_gan", "file": "students001.txt", "frame_step": 10}
    raw["eval"]["datasets"]["s1_sgan"] = ["s1_sgan"]
    (root / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    ran = _ran(_run(["dvc", "repro"], root))
    new = {"evaluate_learned@irl_risk-s1_sgan", "evaluate_baseline@potential_field-s1_sgan",
           "evaluate_baseline@ground_truth-s1_sgan", "dataset@s1_sgan", "compare_learned@irl_risk-s1_sgan-reactive"}
    assert new <= ran and "report" in ran, ran
    assert not {s for s in ran if s.startswith(("train", "select")) or s.endswith("-students001")}, ran
    meta = json.loads((root / "data/scenes/s1_sgan.json").read_text())
    assert meta["format"] == "social_gan" and meta["pinned"] is False and meta["annotation_hz"] == 2.5
    assert "s1_sgan" in (root / "reports/report.md").read_text()

    # docs/failure-and-recovery.md: a params file that does not validate stops `dvc repro` before
    # any stage runs; a stage that fails loses its outputs (DVC deletes them before the command), and
    # `dvc checkout` brings back the last good ones from the cache, byte for byte.
    good = (root / "params.yaml").read_text()
    (root / "params.yaml").write_text(good + "trian:\n  seeds: [0]\n")
    proc = _repro_with(root)
    assert proc.returncode != 0 and "trian: unknown key (misspelt?)" in proc.stderr + proc.stdout
    assert _ran(proc.stdout + proc.stderr) == {"validate"}
    (root / "params.yaml").write_text(good)
    _run(["dvc", "repro"], root)
    before = {p: p.read_bytes() for p in (root / "reports").rglob("*") if p.is_file()}
    raw = yaml.safe_load(good)
    raw["report"]["recordings_per_kind"] = 1
    (root / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    fake = root / "failing-bin"                     # the report command fails (a crash, a full disk, ...)
    fake.mkdir()
    (fake / "socialnav").write_text(f'#!/bin/sh\n[ "$1" = report ] && {{ echo "error: simulated" >&2; exit 2; }}\n'
                                    f'exec {BIN / "socialnav"} "$@"\n')
    (fake / "socialnav").chmod(0o755)
    proc = _repro_with(root, fake)
    assert proc.returncode != 0 and _ran(proc.stdout + proc.stderr) == {"validate", "report"}
    assert not (root / "reports/report.md").exists()            # DVC removed the outputs first
    _run(["dvc", "checkout"], root)
    assert {p: p.read_bytes() for p in (root / "reports").rglob("*") if p.is_file()} == before


def _repro_with(root: Path, *first: Path) -> subprocess.CompletedProcess:
    """``dvc repro`` with ``first`` ahead of the venv on PATH; the completed process, failed or not."""
    path = os.pathsep.join([*map(str, first), str(BIN), os.environ.get("PATH", "")])
    return subprocess.run(["dvc", "repro"], cwd=root, env={**os.environ, "PATH": path}, capture_output=True,
                          text=True, timeout=900)

