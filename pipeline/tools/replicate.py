"""Command `replicate` (`make replicate`): rerun the benchmark as other draws and measure the first run's intervals.

A learned number is one draw of a chaotic training run; its prediction interval says where another draw's mean
should fall. Two replicas test that (:data:`REPLICAS`):

- ``seeds``: the benchmark on as many new seeds, disjoint from ``benchmark.seeds`` (5–9 for the default 0–4);
- ``native``: the same seeds on the native float path (``SOCIALNAV_FLOAT_PATH=native``): other float bits on this
  machine, standing in for another machine.

Each replica is a clone of this repository's HEAD at ``replicas/<name>/`` (ignored by git) with this params.yaml
and the replica's change, whose own ``socialnav repro bench_report`` runs there with this checkout's environment
(a second `make replicate` goes on where the first stopped: DVC finds the finished stages). The first run's
``reports/benchmark.json`` must exist (`make benchmark`). Then ``reports/replication.md`` and
``replication.json`` (:mod:`socialnav.report.replication`): every learned row's replica mean against the first
run's prediction interval, and the coverage.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from socialnav.config import ConfigError, Params, load_params
from socialnav.errors import InputError
from socialnav.io import Staged
from socialnav.params_edit import set_value

REPLICAS = {"seeds": "new seeds, disjoint from the first run's", "native": "the native float path, the same seeds"}
ROOT = Path("replicas")
OUTPUTS = ("replication.md", "replication.json")


def replica_seeds(first: list[int], seeds: list[int] | None = None) -> list[int]:
    """The seed replica's seeds: ``seeds``, or as many as the first run's starting after its largest; refused in one
    line when they overlap the first run's or are fewer than 2."""
    chosen = list(seeds) if seeds else [max(first) + 1 + i for i in range(len(first))]
    if len(set(chosen)) < 2:
        raise InputError(f"replication seeds {chosen}: need at least 2 distinct seeds (a prediction interval is over "
                         "seeds)")
    overlap = sorted(set(chosen) & set(first))
    if overlap:
        raise InputError(f"replication seeds {chosen} overlap the first run's benchmark.seeds {list(first)} at "
                         f"{overlap}: a replica needs new seeds")
    return chosen


def _dirty(repo: Path) -> list[str]:
    """Tracked files with uncommitted changes, but params.yaml (which the replica copies)."""
    out = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=repo, capture_output=True,
                         text=True, check=True).stdout
    return [line[3:] for line in out.splitlines() if line[3:] != "params.yaml"]


def prepare(repo: Path, name: str, overrides: dict[tuple[str, ...], object]) -> Path:
    """``replicas/<name>``: a clone of ``repo`` at its HEAD (made, or moved to HEAD), its params.yaml ``repo``'s with
    ``overrides``."""
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True,
                          check=True).stdout.strip()
    where = repo / ROOT / name
    if not (where / ".git").is_dir():
        where.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(["git", "clone", "--quiet", str(repo.resolve()), str(where)], check=True)
    subprocess.run(["git", "fetch", "--quiet", "origin"], cwd=where, check=True)
    subprocess.run(["git", "checkout", "--quiet", "--detach", head], cwd=where, check=True)
    lines = (repo / "params.yaml").read_text(encoding="utf-8").splitlines(keepends=True)
    for path, value in overrides.items():
        lines = set_value(lines, path, value, repo / "params.yaml")
    (where / "params.yaml").write_text("".join(lines), encoding="utf-8")
    try:
        load_params(where / "params.yaml")
    except ConfigError as e:
        raise InputError(f"replica {name}: its params.yaml does not validate:\n{e}") from None
    return where


def environment(where: Path, name: str) -> dict[str, str]:
    """The replica's environment: its own code first on the path, and its float path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(where.resolve()), *filter(None, [env.get("PYTHONPATH")])])
    if name == "native":
        env["SOCIALNAV_FLOAT_PATH"] = "native"
    else:
        env.pop("SOCIALNAV_FLOAT_PATH", None)
    return env


def _run_benchmark(where: Path, env: dict[str, str]) -> None:
    subprocess.run([sys.executable, "-m", "pipeline.cli", "repro", "bench_report"], cwd=where, env=env, check=True)


def run(params: Params, repo: Path = Path("."), replicas: list[str] | None = None, seeds: list[int] | None = None,
        out: Path = Path("reports"), report_only: bool = False,
        run_benchmark: Callable[[Path, dict[str, str]], None] = _run_benchmark) -> dict:
    """Prepare and run each replica (unless ``report_only``), then write the replication report into ``out``."""
    from socialnav.report import replication

    repo = Path(repo)
    names = list(replicas or REPLICAS)
    unknown = [n for n in names if n not in REPLICAS]
    if unknown:
        raise InputError(f"replica(s) {unknown}: expected some of {list(REPLICAS)}")
    first_path = repo / "reports" / "benchmark.json"
    if not first_path.is_file():
        raise InputError(f"{first_path}: not found; run `make benchmark` first (the replicas are checked against it)")
    first = json.loads(first_path.read_text())
    first_seeds = list(params.benchmark.seeds)
    if first.get("seeds") and sorted(first["seeds"]) != sorted(first_seeds):
        raise InputError(f"{first_path}: seeds {first['seeds']}, but benchmark.seeds is {first_seeds}; run `make "
                         "benchmark` for these params first")
    new_seeds = replica_seeds(first_seeds, seeds) if "seeds" in names else []
    if not report_only:
        dirty = _dirty(repo)
        if dirty:
            raise InputError(f"uncommitted changes in {', '.join(dirty[:5])}: a replica is a clone of HEAD, so commit "
                             "them first (params.yaml is copied as it is)")
        for name in names:
            overrides: dict[tuple[str, ...], object] = {("benchmark", "seeds"): new_seeds} if name == "seeds" else {}
            where = prepare(repo, name, overrides)
            print(f"replica {name}: {REPLICAS[name]} in {where}")
            run_benchmark(where, environment(where, name))
    found: dict[str, dict] = {}
    for name in names:
        path = repo / ROOT / name / "reports" / "benchmark.json"
        if not path.is_file():
            raise InputError(f"{path}: not found; run `make replicate` (without --report-only) to compute replica "
                             f"{name}")
        found[name] = json.loads(path.read_text())
    rows = replication.rows(first, found, params.eval.confidence)
    what = {n: REPLICAS[n] + (f" ({', '.join(map(str, found[n].get('seeds', [])))})" if n == "seeds" else "")
            for n in names}
    with Staged() as staged:
        staged.write(Path(out) / OUTPUTS[0], lambda p: p.write_text(
            replication.markdown(rows, first_seeds, what, params.eval.confidence), encoding="utf-8"))
        staged.write(Path(out) / OUTPUTS[1], lambda p: p.write_text(
            json.dumps(replication.to_json(rows, what), indent=2) + "\n"))
    for name in names:
        k, n = replication.coverage(rows, name)
        print(f"replica {name}: {k} of {n} learned rows inside the first run's prediction interval"
              + (f" ({k / n:.0%})" if n else ""))
    return {name: replication.coverage(rows, name) for name in names}
