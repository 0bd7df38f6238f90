"""dvc.yaml's deps cover every package module a stage imports, so a code change makes its stage stale.

dvc.yaml's code deps are written by ``socialnav dvc-deps`` (pipeline/tools/dvc_deps.py) from the imports; the first
test checks that it is current, the others that the closure it starts from is right.

Each stage runs ``socialnav <command>``, which calls ``pipeline/<command>.py``. The modules a stage
can execute are that file plus the transitive closure of its ``import`` statements inside
``socialnav`` and ``pipeline`` — found statically, so imports inside functions (torch, rerun and
the learned controller are imported lazily) count too. ``pipeline/cli.py`` is not a dep: it only
parses arguments (and fills a stage's own key, from $DVC_STAGE, into dvc.yaml's placeholders).
Docstring-only ``__init__.py`` files execute nothing and are skipped.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from pipeline.tools.dvc_deps import closure, code_deps, rewrite
from pipeline.tools.dvc_deps import imports as _imports

ROOT = Path(__file__).resolve().parents[2]


def test_dvc_yaml_code_deps_are_what_the_imports_make_them():
    text = (ROOT / "dvc.yaml").read_text()
    assert rewrite(text) == text, "dvc.yaml's code deps are stale: run `socialnav dvc-deps`"


def test_code_deps_name_a_folder_only_where_every_file_in_it_runs():
    deps = code_deps(Path("pipeline/evaluate.py"))
    assert deps[0] == "pipeline/evaluate.py"
    assert "socialnav/control" in deps and "socialnav/control/learned.py" not in deps   # every controller runs
    assert "socialnav/env" not in deps and "socialnav/env/replay.py" in deps            # env/warm.py does not
    assert "socialnav/env/warm.py" not in deps and "pipeline/cli.py" not in deps


def test_a_stale_dep_list_is_rewritten_and_other_lines_kept():
    text = """stages:
  fetch:   # a comment stays
    cmd: socialnav fetch --out data/raw
    deps:
      - data/params.valid   # so does a data dep's
      - socialnav/io.py
      - pipeline/fetch.py
    params:
      - data.scenes
"""
    new = rewrite(text)
    lines = new.splitlines()
    assert lines[:5] == text.splitlines()[:5]
    assert lines[5:5 + len(code_deps(Path("pipeline/fetch.py")))] == [
        f"      - {d}" for d in code_deps(Path("pipeline/fetch.py"))]
    assert new.endswith("    params:\n      - data.scenes\n") and rewrite(new) == new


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
