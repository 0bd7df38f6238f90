"""Stage `report`: evaluation results, training histories and recordings → reports/.

Outputs (dvc.yaml): ``report.md``, ``figures/`` (PNG), ``plots/`` (drift.csv, training.csv for
``dvc plots``) and ``metrics.json`` (for ``dvc metrics show/diff``). Everything is built in a
temporary folder inside ``out`` first; only when all of it is written are the four outputs moved
into place (renames, rolled back if one fails), so a failure leaves the previous report untouched.
Other files in ``out`` (``.gitkeep``) are never touched.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from importlib import metadata
from pathlib import Path

from socialnav.config import Params, params_hash
from socialnav.io import ensure_writable_dir
from socialnav.methods import is_learned
from socialnav.report.build import ReportInputs, build_report
from socialnav.report.results import (
    discover_methods,
    load_crowds,
    load_eval,
    load_recordings,
    load_scenes,
    load_training,
)
from socialnav.report.reward_probe import load_reward_probe

OUTPUTS = ("report.md", "figures", "plots", "metrics.json", "summary.md")
PACKAGES = ("numpy", "torch", "pandas", "dvc", "rerun-sdk", "matplotlib")


def package_versions() -> dict[str, str]:
    out = {"python": sys.version.split()[0]}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def git_commit(cwd: Path | None = None) -> str | None:
    """``git rev-parse --short HEAD``, or None where git or a repository is unavailable."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=cwd, capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return head or None


def collect_inputs(params: Params, eval_dir: Path, models: Path, recordings: Path, scenes: Path,
                   params_path: Path | None = None, reward_probe: Path | None = None) -> ReportInputs:
    """Read every input artifact (InputError if ``eval_dir`` is missing or a file is malformed)."""
    known = list(dict.fromkeys(list(params.train.methods) + list(params.eval.baselines)))
    datasets = dict(params.eval.datasets)
    methods = discover_methods(eval_dir, known)
    results = load_eval(eval_dir, methods, list(datasets), params.eval.confidence)
    learned = [m for m in methods if is_learned(m)]
    scene_names = list(dict.fromkeys(list(params.train.scenes) + [s for v in datasets.values() for s in v]))
    return ReportInputs(
        methods=methods,
        datasets=datasets,
        segments=list(params.eval.drift_segments),
        results=results,
        crowd=params.eval.crowd,
        compared=load_crowds(eval_dir, methods, list(datasets), list(params.eval.compare_crowds),
                             params.eval.confidence),
        training=load_training(models, learned, list(params.train.seeds)),
        recordings=load_recordings(recordings, methods, list(datasets)),
        scenes=load_scenes(scenes, scene_names),
        train_scenes=list(params.train.scenes),
        seeds=list(params.train.seeds),
        params_hash=params_hash(params),
        git_commit=git_commit(Path(params_path).resolve().parent if params_path else None),
        versions=package_versions(),
        confidence=params.eval.confidence,
        report_confidence=params.report.confidence,
        recordings_per_kind=params.report.recordings_per_kind,
        control_every=params.env.control_every,
        fps=params.data.fps,
        reward_probe=None if reward_probe is None else load_reward_probe(reward_probe),
    )


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


def install(built: Path, out: Path, names: tuple[str, ...] = OUTPUTS) -> None:
    """Move ``built/<name>`` to ``out/<name>`` for every name; all or nothing.

    The previous outputs are first renamed into a backup folder; if any move fails they are
    renamed back. Renames stay inside ``out``'s file system, so each one is atomic.
    """
    backup = Path(tempfile.mkdtemp(prefix=f".report-old.{os.getpid()}.", dir=out))
    moved: list[str] = []
    try:
        for name in names:
            if (out / name).exists() or (out / name).is_symlink():
                os.replace(out / name, backup / name)
            moved.append(name)
            os.replace(built / name, out / name)
    except BaseException:
        for name in reversed(moved):
            _remove(out / name)  # the new output, if it got there
            if (backup / name).exists() or (backup / name).is_symlink():
                os.replace(backup / name, out / name)
        raise
    finally:
        shutil.rmtree(backup, ignore_errors=True)


def run(params: Params, eval_dir: Path, models: Path, recordings: Path, scenes: Path, out: Path,
        params_path: Path | None = None, reward_probe: Path | None = None) -> Path:
    """Write ``out``/report.md, figures/, plots/, metrics.json; returns the path of report.md."""
    # The output folder first (a file there, no permission: at once), which also removes the staging folders of
    # reports that died (socialnav.io.remove_stale_temps).
    out = ensure_writable_dir(Path(out), "the report")
    inputs = collect_inputs(params, Path(eval_dir), Path(models), Path(recordings), Path(scenes), params_path,
                            reward_probe)
    tmp = Path(tempfile.mkdtemp(prefix=f".report-new.{os.getpid()}.", dir=out))
    try:
        build_report(inputs, tmp, report_dir=out)
        install(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    n = sum(1 for _ in (out / "figures").glob("*.png"))
    print(f"report: {out / 'report.md'} ({len(inputs.results)} method×dataset results, {n} figures)")
    return out / "report.md"
