"""No name of params.yaml reaches a shell, even when `socialnav validate` is skipped (`dvc repro -s`).

dvc.yaml's commands hold no ``${...}``: a foreach / matrix stage spells its key as a placeholder
(``'{dataset}'``) that the CLI fills in from ``$DVC_STAGE`` after checking it against the name rule.
A hostile key in params.yaml becomes a stage address that the CLI refuses: exit 2, one line, and the
command it carries never runs (no file appears). A good key still reaches the stage.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from pipeline.cli import StageAddressError, stage_arguments, stage_values

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent


def test_no_dvc_yaml_command_templates_a_value():
    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    for name, stage in stages.items():
        cmd = stage.get("do", stage)["cmd"]
        assert "${" not in cmd, (name, cmd)
        for field in re.findall(r"\{(\w+)\}", cmd):      # each placeholder is quoted (fish expands {x} bare)
            assert f"'{{{field}}}'" in cmd or re.search(rf"'[^' ]*\{{{field}\}}[^' ]*'", cmd), (name, cmd)


@pytest.mark.parametrize("address, values", [
    ("dataset@zara", {"dataset": "zara"}),
    ("dataset@a-b.c", {"dataset": "a-b.c"}),
    ("features@risk", {"feature_set": "risk"}),
    ("train@irl_risk-12", {"method": "irl_risk", "seed": "12"}),
    ("evaluate_learned@irl_risk-students-001", {"method": "irl_risk", "dataset": "students-001"}),
    ("evaluate_baseline@orca_k5-zara", {"method": "orca_k5", "dataset": "zara"}),
    ("record_scenes@uni", {"dataset": "uni"}),
    ("compare_learned@irl_risk-students-001-reactive", {"method": "irl_risk", "dataset": "students-001",
                                                         "crowd": "reactive"}),
    ("compare_baseline@orca_k5-zara-replay", {"method": "orca_k5", "dataset": "zara", "crowd": "replay"}),
])
def test_a_stage_address_splits_into_its_fields(address, values):
    assert stage_values(address) == values


@pytest.mark.parametrize("address", [
    "dataset@x; touch PWNED; #", "dataset@$(touch PWNED)", "dataset@..", "dataset@a/b", "dataset@", "dataset",
    "train@irl_risk-0; touch PWNED", "train@irl_risk-", "train@irl_risk-99999999999", "train@a`b`-0",
    "evaluate_learned@irl_risk", "nosuchstage@x", "report", "select@a b",
    "compare_learned@irl_risk-zara", "compare_learned@irl_risk-zara-sideways", "compare_baseline@orca-zara-;x",
])
def test_a_hostile_or_malformed_address_is_refused(address):
    with pytest.raises(StageAddressError, match=r"\$DVC_STAGE"):
        stage_values(address)


def test_placeholders_are_filled_only_from_a_checked_address():
    args = ["--method", "{method}", "--out", "data/models/{method}/seeds/seed_{seed}"]
    assert stage_arguments(args, {"DVC_STAGE": "train@rl_risk-3"}) == [
        "--method", "rl_risk", "--out", "data/models/rl_risk/seeds/seed_3"]
    assert stage_arguments(["--name", "zara"], {}) == ["--name", "zara"]          # by hand: untouched
    with pytest.raises(StageAddressError, match="by hand, give the value itself"):
        stage_arguments(args, {})
    with pytest.raises(StageAddressError, match="has no seed"):
        stage_arguments(args, {"DVC_STAGE": "select@rl_risk"})


def _repo(tmp_path: Path, raw: dict) -> Path:
    """A DVC project with this repository's dvc.yaml and code, ``raw`` as params.yaml, an empty data/scenes."""
    root = tmp_path / "repo"
    for part in ("pipeline", "socialnav"):
        shutil.copytree(REPO / part, root / part, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy2(REPO / "dvc.yaml", root / "dvc.yaml")
    (root / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    (root / "data" / "scenes").mkdir(parents=True)
    (root / "data" / "scenes" / ".keep").write_text("")
    for cmd in (["git", "init", "-q"], ["dvc", "init", "-q"], ["dvc", "config", "core.analytics", "false"]):
        subprocess.run(cmd, cwd=root, env=_env(), check=True, capture_output=True)
    return root


def _env() -> dict:
    return {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}",
            "PYTHONPATH": f"{REPO}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}


def _dvc_single(root: Path, *stages: str) -> subprocess.CompletedProcess:
    """`dvc repro -s` of each stage alone (no upstream stage, so no validate), going on after a failure."""
    return subprocess.run(["dvc", "repro", "-s", "--keep-going", *stages], cwd=root, env=_env(), capture_output=True,
                          text=True, timeout=120)


def test_dvc_repro_s_on_a_hostile_name_runs_nothing(tmp_path):
    if shutil.which("dvc", path=str(BIN)) is None:
        pytest.skip("dvc not installed next to the test interpreter")
    from socialnav.config import Params

    raw = Params().model_dump(mode="json", by_alias=True)
    hostile = "x; touch PWNED; #"
    raw["eval"]["datasets"] = {"students001": ["students001"], hostile: ["students001"]}
    raw["train"]["methods"] = ["irl_risk", hostile]
    raw["train"]["seeds"] = [0, "1; touch PWNED; #"]
    root = _repo(tmp_path, raw)
    for dep in (f"data/datasets/{hostile}", "data/features"):   # deps DVC checks
        (root / dep).mkdir(parents=True)
        (root / dep / ".keep").write_text("")
    (root / "data/method_params").mkdir(parents=True)
    for method in (hostile, "irl_risk"):                        # the train stages' files of their method's values
        (root / "data/method_params" / f"{method}.json").write_text("{}")
    # A foreach key, a matrix method and a matrix seed (the other stages share the code: the unit tests above).
    hostile_stages = (f"record_scenes@{hostile}", f"train@{hostile}-0", "train@irl_risk-1; touch PWNED; #")
    res = _dvc_single(root, *hostile_stages, "dataset@students001")
    errors = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert res.returncode != 0 and "Traceback" not in res.stderr, res.stderr
    assert len([e for e in errors if "$DVC_STAGE" in e]) == len(hostile_stages), res.stderr
    for stage in hostile_stages:
        assert f"Running stage '{stage}'" in res.stdout, res.stdout             # DVC ran each one's command ...
    assert not list(root.rglob("PWNED")) and not (tmp_path / "PWNED").exists()  # ... and the shell ran no name
    # A good key passes the placeholder and reaches the stage, which refuses the hostile params file itself.
    good = res.stderr.split("ERROR: failed to reproduce")[0].rsplit("$DVC_STAGE", 1)[1]
    assert "error: params.yaml: invalid parameters" in good and "eval.datasets['x; touch PWNED; #']" in good
