"""Every remedy names a stage that exists (issue 52, item 2): the stage addresses a message can show come from one
table (socialnav/stages.py), which must agree with dvc.yaml and with what `dvc stage list` expands it to.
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

from socialnav.artifacts import EvalFolder, EvalMetrics, SeedChoice, Selection
from socialnav.config import Params
from socialnav.errors import InputError
from socialnav.stages import STAGE_FIELDS, address, stage_of_eval_folder, stage_of_selection

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
STAGE_IN_MESSAGE = re.compile(r"the dvc\.yaml stage (\S+?);")


def test_the_table_is_dvc_yaml_s_keys_in_order():
    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    keyed = {}
    for name, stage in stages.items():
        if "matrix" in stage:
            keyed[name] = tuple(stage["matrix"])
        elif "foreach" in stage:
            keyed[name] = (STAGE_FIELDS.get(name, ("?",))[0],)     # a foreach has one field; its name is ours
    assert keyed == STAGE_FIELDS


@pytest.fixture(scope="module")
def stage_list(tmp_path_factory) -> set[str]:
    """`dvc stage list` of this repository's dvc.yaml on the default params."""
    if shutil.which("dvc", path=str(BIN)) is None:
        pytest.skip("dvc not installed next to the test interpreter")
    root = tmp_path_factory.mktemp("stages")
    shutil.copy2(REPO / "dvc.yaml", root / "dvc.yaml")
    shutil.copy2(REPO / "params.yaml", root / "params.yaml")
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    for cmd in (["git", "init", "-q"], ["dvc", "init", "-q"], ["dvc", "config", "core.analytics", "false"]):
        subprocess.run(cmd, cwd=root, env=env, check=True, capture_output=True)
    out = subprocess.run(["dvc", "stage", "list", "--name-only"], cwd=root, env=env, check=True, capture_output=True,
                         text=True, timeout=300).stdout
    return set(out.split())


def _default_folders() -> list[tuple[str, str]]:
    """(folder, the stage that writes it) for one of every kind of evaluation and selection folder dvc.yaml writes."""
    p = Params()
    learned, baseline, dataset = p.train.methods[0], p.eval.baselines[0], next(iter(p.eval.datasets))
    fold = next(iter(p.benchmark.folds))
    bench_learned, bench_baseline = p.benchmark.methods[0], p.benchmark.baselines[0]
    crowd = p.eval.compare_crowds[0]
    return [
        (f"data/eval/{learned}/{dataset}", address("evaluate_learned", method=learned, dataset=dataset)),
        (f"data/eval/{baseline}/{dataset}", address("evaluate_baseline", method=baseline, dataset=dataset)),
        (f"data/recordings/{baseline}/{dataset}", address("evaluate_baseline", method=baseline, dataset=dataset)),
        (f"data/eval/{learned}/{dataset}/crowd_{crowd}",
         address("compare_learned", method=learned, dataset=dataset, crowd=crowd)),
        (f"data/eval/{baseline}/{dataset}/crowd_{crowd}",
         address("compare_baseline", method=baseline, dataset=dataset, crowd=crowd)),
        (f"data/benchmark_eval/{fold}/{bench_learned}", address("bench_evaluate_learned", fold=fold,
                                                                method=bench_learned)),
        (f"data/benchmark_eval/{fold}/{bench_baseline}", address("bench_evaluate_baseline", fold=fold,
                                                                 method=bench_baseline)),
        (f"data/benchmark_eval/{fold}/{bench_learned}/crowd_{crowd}",
         address("bench_compare_learned", fold=fold, method=bench_learned, crowd=crowd)),
        (f"data/benchmark_eval/{fold}/{bench_baseline}/crowd_{crowd}",
         address("bench_compare_baseline", fold=fold, method=bench_baseline, crowd=crowd)),
    ]


@pytest.mark.parametrize(("folder", "stage"), _default_folders())
def test_every_evaluation_folder_names_the_stage_that_writes_it(folder, stage, stage_list):
    assert stage_of_eval_folder(folder) == stage
    assert stage in stage_list


def test_a_selection_names_its_select_stage(stage_list):
    p = Params()
    method, fold, bench_method = p.train.methods[0], next(iter(p.benchmark.folds)), p.benchmark.methods[0]
    main = stage_of_selection(f"data/models/{method}/selected.json")
    bench = stage_of_selection(f"data/benchmark/{fold}/models/{bench_method}/selected.json")
    assert main == f"select@{method}" and bench == f"bench_select@{fold}-{bench_method}"
    assert {main, bench} <= stage_list


def _metrics(method: str, dataset: str) -> EvalMetrics:
    return EvalMetrics(method=method, dataset=dataset, n_episodes=2, n_rows=2, seeds=(0,),
                       metrics={"success": {"mean": 0.5, "boot_lo": 0.0, "boot_hi": 1.0, "seed_lo": None,
                                            "seed_hi": None, "n_seeds": 1}})


@pytest.mark.parametrize("kind", ["fold", "crowd", "fold_crowd", "main"])
def test_a_tampered_evaluation_names_the_stage_that_rewrites_it(tmp_path, kind, stage_list):
    # The cases a hostile probe found named stages that do not exist (evaluate_baseline@zara1-potential_field).
    where = {"fold": "data/benchmark_eval/zara1/potential_field",
             "crowd": "data/eval/potential_field/students001/crowd_reactive",
             "fold_crowd": "data/benchmark_eval/zara1/irl_risk/crowd_reactive",
             "main": "data/eval/irl_risk/students001"}[kind]
    folder = EvalFolder(tmp_path / where)
    folder.write(pd.DataFrame({"seed": [0, 0], "success": [True, False]}), _metrics("m", "d"))
    text = folder.metrics_path.read_text()
    folder.metrics_path.write_text(text.replace('"mean": 0.5', '"mean": 0.6'))
    for read in (folder.read_metrics, folder.read_episodes):
        with pytest.raises(InputError) as e:
            read()
        named = STAGE_IN_MESSAGE.findall(str(e.value))
        assert named and named[0] in stage_list, str(e.value)


def test_a_tampered_selection_names_the_stage_that_rewrites_it(tmp_path, stage_list):
    path = tmp_path / "data/benchmark/univ/models/irl_risk/selected.json"
    path.parent.mkdir(parents=True)
    sel = Selection(method="irl_risk", select_by="svf_diff", best_seed=0,
                    seeds={0: SeedChoice(3, 1.25, 0.5, "a" * 64, "fp0")})
    sel.write(path)
    obj = json.loads(path.read_text())
    obj["seeds"]["0"]["iteration"] = 4
    path.write_text(json.dumps(obj))
    with pytest.raises(InputError) as e:
        Selection.read(path, "irl_risk")
    assert STAGE_IN_MESSAGE.findall(str(e.value)) == ["bench_select@univ-irl_risk"]
    assert "bench_select@univ-irl_risk" in stage_list
