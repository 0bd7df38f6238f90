"""Stage `bench_report`: the benchmark's evaluations → ``reports/benchmark.md``, ``benchmark_summary.md`` and
``benchmark.json``.

Reads ``<eval>/<fold>/<method>/`` (episodes.parquet, metrics.json checked by its digest) for every fold of
``benchmark.folds`` and every method of ``benchmark.methods`` and ``benchmark.baselines``, and the same under
``crowd_<crowd>/`` for each crowd of ``eval.compare_crowds`` (stages bench_compare_*), and builds the tables of
:mod:`socialnav.report.benchmark`: one benchmark per protocol. The three files are written beside their places
and put there together, so a failure leaves the previous ones as they were.
"""

from __future__ import annotations

import json
from pathlib import Path

from socialnav.artifacts import EvalFolder
from socialnav.config import Params, params_hash
from socialnav.errors import InputError
from socialnav.io import Staged, ensure_writable_dir
from socialnav.report import benchmark
from socialnav.report.figures import fold_outcome_figure
from socialnav.stages import address

OUTPUTS = ("benchmark.md", "benchmark_summary.md", "benchmark.json", "benchmark_outcomes.png")


def load(params: Params, eval_dir: Path, crowd: str | None = None) -> dict[tuple[str, str], object]:
    """``{(fold, method): episodes}`` of every fold and method (against ``crowd``: its comparison's); InputError
    naming the first missing folder and its stage."""
    bench = params.benchmark
    if not bench.folds:
        raise InputError("benchmark.folds is empty: nothing to report (the default is the literature's five folds)")
    methods = list(bench.methods) + list(bench.baselines)
    out = {}
    for fold in bench.folds:
        for method in methods:
            where = Path(eval_dir) / fold / method
            folder = EvalFolder(where if crowd is None else where / f"crowd_{crowd}")
            if not folder.episodes_path.is_file():
                kind = "learned" if method in bench.methods else "baseline"
                stage = (address(f"bench_evaluate_{kind}", fold=fold, method=method) if crowd is None
                         else address(f"bench_compare_{kind}", fold=fold, method=method, crowd=crowd))
                raise InputError(f"{folder.episodes_path}: not found (run `make benchmark`, or the dvc.yaml stage "
                                 f"{stage})")
            folder.read_metrics()   # its digest: a half-written or edited evaluation is refused here
            out[(fold, method)] = folder.read_episodes()
    return out


def run(params: Params, eval_dir: Path, out: Path, git_commit: str | None = None) -> benchmark.Benchmark:
    """Build the benchmark's tables and write them into ``out``; returns what they show."""
    bench = params.benchmark
    episodes = load(params, Path(eval_dir))
    methods = list(bench.methods) + list(bench.baselines)
    result = benchmark.build(episodes, list(bench.folds), methods, bench.reference, params.eval.bootstrap,
                             params.eval.confidence)
    crowds: dict[str, benchmark.Benchmark] = {
        crowd: benchmark.build(load(params, Path(eval_dir), crowd), list(bench.folds), methods, bench.reference,
                               params.eval.bootstrap, params.eval.confidence, paired=False)
        for crowd in params.eval.compare_crowds}
    result = benchmark.with_crowds(result, params.eval.crowd, crowds)
    h = params_hash(params, benchmark=True)
    ensure_writable_dir(Path(out), "the benchmark report")
    with Staged() as staged:
        staged.write(Path(out) / OUTPUTS[0],
                     lambda p: p.write_text(benchmark.markdown(result, params_hash=h, git_commit=git_commit),
                                            encoding="utf-8"))
        staged.write(Path(out) / OUTPUTS[1],
                     lambda p: p.write_text(benchmark.summary(result, params_hash=h), encoding="utf-8"))
        staged.write(Path(out) / OUTPUTS[2],
                     lambda p: p.write_text(json.dumps(benchmark.to_json(result), indent=2) + "\n"))
        staged.write(Path(out) / OUTPUTS[3],
                     lambda p: fold_outcome_figure(p, result.folds, benchmark.outcome_points(result)))
    print(f"{Path(out) / OUTPUTS[0]}: {len(result.folds)} folds x {len(methods)} methods, "
          f"{len(result.comparisons)} paired comparisons")
    return result
