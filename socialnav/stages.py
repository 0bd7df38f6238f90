"""dvc.yaml's stage names and the fields of their keys, in one table: what parses ``$DVC_STAGE`` and what names
the stage a message tells the reader to rerun.

A foreach / matrix stage's address is ``<stage>@<key>``, the key being its fields' values joined by '-' in the
order of :data:`STAGE_FIELDS` (DVC joins a matrix's axes in the order dvc.yaml lists them;
tests/reliability/test_stage_names.py checks the table against dvc.yaml and ``dvc stage list``).

Layer: above ``socialnav.errors`` only; any layer may use it.
"""

from __future__ import annotations

from pathlib import Path

STAGE_FIELDS: dict[str, tuple[str, ...]] = {
    "dataset": ("dataset",),
    "features": ("feature_set",),
    "train": ("method", "seed"),
    "select": ("method",),
    "evaluate_learned": ("method", "dataset"),
    "evaluate_baseline": ("method", "dataset"),
    "compare_learned": ("method", "dataset", "crowd"),
    "compare_baseline": ("method", "dataset", "crowd"),
    "record_scenes": ("dataset",),
    # The benchmark's fold axis (make benchmark): neither a fold nor a method holds a '-', so the key splits at each.
    "bench_dataset": ("fold",),
    "bench_method_params": ("fold",),
    "bench_train": ("fold", "method", "seed"),
    "bench_select": ("fold", "method"),
    "bench_evaluate_learned": ("fold", "method"),
    "bench_evaluate_baseline": ("fold", "method"),
    "bench_compare_learned": ("fold", "method", "crowd"),
    "bench_compare_baseline": ("fold", "method", "crowd"),
}
BENCHMARK_EVAL = "benchmark_eval"   # data/benchmark_eval/<fold>/<method>[/crowd_<crowd>]: the folds' evaluations
CROWD_PREFIX = "crowd_"             # <evaluation>/crowd_<crowd>: the comparison against another crowd


def address(stage: str, **values: object) -> str:
    """The DVC address of ``stage`` for ``values`` (each field of :data:`STAGE_FIELDS`); KeyError for a stage
    without a key or a missing field.

    >>> address("bench_evaluate_baseline", fold="zara1", method="potential_field")
    'bench_evaluate_baseline@zara1-potential_field'
    """
    return f"{stage}@" + "-".join(str(values[f]) for f in STAGE_FIELDS[stage])


def stage_of_eval_folder(folder: str | Path) -> str:
    """The address of the stage that writes an evaluation folder (metrics.json, episodes.parquet) or a recordings
    folder: ``<root>/<method>/<dataset>`` (evaluate_*), ``<root>/benchmark_eval/<fold>/<method>``
    (bench_evaluate_*), either with ``/crowd_<crowd>`` (compare_*, bench_compare_*).

    >>> stage_of_eval_folder("data/eval/potential_field/students001/crowd_reactive")
    'compare_baseline@potential_field-students001-reactive'
    """
    from socialnav.methods import is_learned

    folder, crowd = Path(folder), None
    if folder.name.startswith(CROWD_PREFIX):
        folder, crowd = folder.parent, folder.name[len(CROWD_PREFIX):]
    bench = folder.parent.parent.name == BENCHMARK_EVAL
    if bench:
        values = {"fold": folder.parent.name, "method": folder.name}
    else:
        values = {"method": folder.parent.name, "dataset": folder.name}
    kind = "learned" if is_learned(values["method"]) else "baseline"
    stage = ("bench_" if bench else "") + ("compare" if crowd is not None else "evaluate") + f"_{kind}"
    return address(stage, **values, crowd=crowd)


def stage_of_selection(path: str | Path) -> str:
    """The address of the stage that writes a ``selected.json``: ``<root>/<method>/selected.json`` (select) or
    ``<root>/benchmark/<fold>/models/<method>/selected.json`` (bench_select).

    >>> stage_of_selection("data/benchmark/univ/models/irl_risk/selected.json")
    'bench_select@univ-irl_risk'
    """
    method = Path(path).parent
    fold = method.parent.parent
    if method.parent.name == "models" and fold.parent.name == "benchmark":
        return address("bench_select", fold=fold.name, method=method.name)
    return address("select", method=method.name)


def rebuild_with(stage: str) -> str:
    """How a message says to rebuild what ``stage`` (an address) writes."""
    return f"`socialnav repro` (the dvc.yaml stage {stage}; `dvc repro -f -s {stage}` if DVC finds it up to date)"
