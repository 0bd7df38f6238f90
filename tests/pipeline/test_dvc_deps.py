"""dvc.yaml's deps cover every package module a stage imports, so a code change makes its stage stale.

Each stage runs ``socialnav <command>``, which calls ``pipeline/<command>.py``. The modules a stage
can execute are that file plus the transitive closure of its ``import`` statements inside
``socialnav`` and ``pipeline`` — found statically, so imports inside functions (torch, rerun and
the learned controller are imported lazily) count too. ``pipeline/cli.py`` is not a dep: it only
parses arguments (and fills a stage's own key, from $DVC_STAGE, into dvc.yaml's placeholders).
Docstring-only ``__init__.py`` files execute nothing and are skipped.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("socialnav", "pipeline")


def _module_file(name: str) -> Path | None:
    """The file of module ``name`` in this repository (a package: its __init__.py), or None."""
    base = ROOT.joinpath(*name.split("."))
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    return None


def _imports(path: Path) -> set[str]:
    """Every module name an ``import`` statement in ``path`` may load (anywhere in the file)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)    # `from pkg import submodule`
    if path == ROOT / "socialnav" / "runs.py":    # build_trainer imports the registry's trainers by name
        from socialnav.methods import TRAINERS

        out.update(t.factory.partition(":")[0] for t in TRAINERS.values())
    return {n for n in out if n.split(".")[0] in PACKAGES}


def _executes_code(path: Path) -> bool:
    body = ast.parse(path.read_text()).body
    return not (path.name == "__init__.py" and all(isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant)
                                                   for n in body))


def closure(entry: Path) -> set[Path]:
    """The repository files (relative to the root) that running ``entry`` can execute."""
    seen: set[Path] = set()
    todo = [entry]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for name in _imports(path):
            parts = name.split(".")
            for i in range(1, len(parts) + 1):          # importing a.b.c runs a/__init__, a/b/__init__, a/b/c
                f = _module_file(".".join(parts[:i]))
                if f is not None and f not in seen:
                    todo.append(f)
    return {p.relative_to(ROOT) for p in seen if _executes_code(p)}


def stages() -> dict[str, tuple[Path, list[str]]]:
    """``{stage: (pipeline/<command>.py, deps)}`` of every dvc.yaml stage."""
    spec = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    out = {}
    for name, stage in spec.items():
        body = stage.get("do", stage)
        command = body["cmd"].split()[1].replace("-", "_")   # `socialnav method-params`: pipeline/method_params.py
        out[name] = (Path("pipeline") / f"{command}.py", [str(d) for d in body["deps"]])
    return out


def uncovered(entry: Path, deps: list[str]) -> list[str]:
    """Files of ``closure(entry)`` that no dep (a file or a folder above it) names."""
    covered = [Path(d) for d in deps]
    return sorted(str(f) for f in closure(ROOT / entry)
                  if not any(f == d or d in f.parents for d in covered))


@pytest.mark.parametrize("stage", sorted(stages()))
def test_deps_cover_every_imported_module(stage):
    entry, deps = stages()[stage]
    assert (ROOT / entry).is_file(), f"{stage}: {entry} does not exist"
    missing = uncovered(entry, deps)
    assert not missing, f"dvc.yaml stage {stage!r}: deps do not cover {missing}"


def test_the_check_fails_when_a_dep_is_removed():
    entry, deps = stages()["evaluate_baseline"]
    code = [d for d in deps if d.startswith(("socialnav", "pipeline"))]
    assert {"socialnav/rl/checkpoint.py", "socialnav/config", "pipeline/evaluate.py"} <= set(code)
    for d in code:   # every code dep is needed: without it something the stage runs is uncovered
        missing = uncovered(entry, [x for x in deps if x != d])
        assert missing and all(m == d or m.startswith(d + "/") for m in missing), d


def test_lazy_imports_inside_functions_are_found():
    # The learned controller (torch) is imported inside make_controller; rerun inside the recorder.
    files = closure(ROOT / "pipeline" / "evaluate.py")
    assert Path("socialnav/control/learned.py") in files and Path("socialnav/rl/checkpoint.py") in files
    assert {Path("socialnav/viz/writer.py"), Path("socialnav/viz/episode.py"), Path("socialnav/viz/arrow.py")} <= files
    assert not any(f.parts[0] == "pipeline" and f.name != "evaluate.py" for f in files)


def test_stages_import_only_the_library():
    # Stage modules (and the tools, pipeline/tools/) share code through socialnav/, never through each other;
    # only the CLI imports them.
    for path in sorted([*(ROOT / "pipeline").glob("*.py"), *(ROOT / "pipeline" / "tools").glob("*.py")]):
        if path.name in ("cli.py", "__init__.py"):
            continue
        others = sorted(n for n in _imports(path) if n.split(".")[0] == "pipeline")
        assert not others, f"{path.relative_to(ROOT)} imports {others}"


def _params_of(stage: str) -> list[str]:
    spec = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"][stage]
    return [str(p) for p in spec.get("do", spec)["params"]]


@pytest.mark.parametrize("stage, section, model, left_out", [
    ("method_params", "features", "FeaturesConfig", {"sets", "scenes"}),
    ("evaluate_learned", "features", "FeaturesConfig", {"sets", "scenes"}),
    ("evaluate_baseline", "features", "FeaturesConfig", {"sets", "scenes"}),
    ("evaluate_learned", "eval", "EvalConfig", {"datasets", "baselines", "compare_crowds"}),
    ("evaluate_baseline", "eval", "EvalConfig", {"datasets", "baselines", "compare_crowds"}),
    # A comparison sets its own crowd and computes no drift.
    ("compare_learned", "features", "FeaturesConfig", {"sets", "scenes"}),
    ("compare_baseline", "features", "FeaturesConfig", {"sets", "scenes"}),
    ("compare_learned", "eval", "EvalConfig", {"datasets", "baselines", "compare_crowds", "crowd", "drift_segments"}),
    ("compare_baseline", "eval", "EvalConfig", {"datasets", "baselines", "compare_crowds", "crowd",
                                                "drift_segments"}),
])
def test_sections_listed_key_by_key_list_every_key_they_read(stage, section, model, left_out):
    # These stages list a section key by key, so that adding a scene or a dataset does not make
    # them stale; a new key in the section must be added here (or it would be silently ignored).
    import socialnav.config as config

    fields = set(getattr(config, model).model_fields)
    listed = {p.split(".", 1)[1] for p in _params_of(stage) if p.startswith(section + ".")}
    assert listed - {"datasets.${item.dataset}"} == fields - left_out, (stage, section)
