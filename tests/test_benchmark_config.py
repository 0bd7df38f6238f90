"""benchmark.*: the literature's split by default, a fold as data, what a fold's stages read, bad folds named."""

from __future__ import annotations

import re

import pytest
from pydantic import ValidationError
from typer.testing import CliRunner

from pipeline.cli import StageAddressError, app, stage_values
from socialnav.config import BUDGET_SECTIONS, UPDATE_SECTIONS, Params, params_hash, run_fingerprint
from socialnav.config.identity import method_params_record
from socialnav.errors import InputError

EVERY = ["seq_eth", "seq_hotel", "students001", "students003", "crowds_zara01", "crowds_zara02", "uni_examples",
         "crowds_zara03"]


def test_the_default_split_is_the_literatures_five_folds():
    folds = Params().benchmark.folds
    tests = {name: f.test for name, f in folds.items()}
    assert tests == {"eth": ["seq_eth"], "hotel": ["seq_hotel"], "univ": ["students001", "students003"],
                     "zara1": ["crowds_zara01"], "zara2": ["crowds_zara02"]}
    for f in folds.values():   # every other scene of the eight, uni_examples and crowds_zara03 training-only
        assert sorted(f.train) == sorted(s for s in EVERY if s not in f.test)
    assert Params().benchmark.methods == ["irl_risk", "irl_sam_gc", "rl_risk", "bc_risk", "gail_risk",
                                          "irl_risk_ttc_nc"]
    assert Params().benchmark.seeds == [0, 1, 2, 3, 4]


def test_a_fold_sees_its_scenes_the_benchmarks_methods_and_no_drift():
    p = Params()
    univ = p.fold("univ")
    assert univ.train.scenes == ["seq_eth", "seq_hotel", "crowds_zara01", "crowds_zara02", "uni_examples",
                                 "crowds_zara03"]
    assert univ.eval.datasets == {"univ": ["students001", "students003"]}
    assert univ.train.methods == p.benchmark.methods and univ.train.seeds == [0, 1, 2, 3, 4]
    assert univ.train.pool_sample == 430 and univ.eval.drift_segments == []
    assert univ.eval.baselines == p.benchmark.baselines and univ.irl == p.irl and univ.env == p.env
    assert univ.gail == p.gail and univ.bc == p.bc and univ.airl == p.airl      # benchmark.budget {}: the main run's
    assert p.train.scenes == ["students003"] and p.train.pool_sample is None     # the main run's own, untouched
    # another training set and pool sample: another run
    assert run_fingerprint(univ, "irl_risk", 0) != run_fingerprint(p.fold("eth"), "irl_risk", 0)
    assert run_fingerprint(univ, "irl_risk", 0) != run_fingerprint(p, "irl_risk", 0)


def test_benchmark_budget_sets_the_folds_budget_keys_and_nothing_else():
    p = Params.model_validate({"benchmark": {"budget": {"irl": 40, "gail": 4}}})
    eth = p.fold("eth")
    assert (eth.irl.iterations, eth.gail.iterations, p.irl.iterations, p.gail.iterations) == (40, 4, 100, 10)
    assert eth.irl.model_dump(exclude={"iterations"}) == p.irl.model_dump(exclude={"iterations"})
    assert eth.gail.model_dump(exclude={"iterations"}) == p.gail.model_dump(exclude={"iterations"})
    assert eth.bc == p.bc and eth.airl == p.airl and eth.rl == p.rl
    # A budget is not a run's identity (a run can be extended): the same fingerprint, another method_params budget.
    assert run_fingerprint(eth, "irl_risk", 0) == run_fingerprint(Params().fold("eth"), "irl_risk", 0)
    assert method_params_record(eth, "rl_risk")["budget"] == {"irl.iterations": 40}
    assert method_params_record(eth, "bc_risk") == method_params_record(Params().fold("eth"), "bc_risk")


def test_benchmark_updates_per_iter_sets_the_folds_policy_updates_beside_their_budget():
    p = Params.model_validate({"benchmark": {"budget": {"irl": 30}, "updates_per_iter": {"irl": 10, "gail": 20}}})
    eth = p.fold("eth")
    assert (eth.irl.iterations, eth.irl.rl_updates_per_iter, p.irl.iterations, p.irl.rl_updates_per_iter) == (
        30, 10, 100, 6)
    assert (eth.gail.iterations, eth.gail.rl_updates_per_iter, p.gail.rl_updates_per_iter) == (10, 20, 60)
    assert eth.irl.model_dump(exclude={"iterations", "rl_updates_per_iter"}) == p.irl.model_dump(
        exclude={"iterations", "rl_updates_per_iter"})
    assert eth.airl == p.airl and eth.bc == p.bc and eth.rl == p.rl
    # Unlike a budget, the updates per iteration change what a run computes: another run, another method_params.
    assert run_fingerprint(eth, "irl_risk", 0) != run_fingerprint(Params().fold("eth"), "irl_risk", 0)
    assert method_params_record(eth, "rl_risk") != method_params_record(Params().fold("eth"), "rl_risk")
    assert method_params_record(eth, "bc_risk") == method_params_record(Params().fold("eth"), "bc_risk")
    # UPDATE_SECTIONS are exactly the trainer sections with the key, and the default's report hash is pinned (the
    # defaults of issue 49: 5 seeds, irl_risk_ttc_nc), so a change to what the hash covers shows here.
    assert set(UPDATE_SECTIONS) == {s for s in BUDGET_SECTIONS if hasattr(getattr(Params(), s), "rl_updates_per_iter")}
    assert params_hash(Params(), benchmark=True) == "eecccf7d5197"
    assert params_hash(p, benchmark=True) != params_hash(
        Params.model_validate({"benchmark": {"budget": {"irl": 30}}}), benchmark=True)
    for bad, message in (({"bc": 3}, "unknown trainer section(s) ['bc']"), ({"irl": 0}, "greater than or equal to 1")):
        with pytest.raises(ValidationError, match=re.escape(message)):
            Params.model_validate({"benchmark": {"updates_per_iter": bad}})


def test_the_main_runs_hash_ignores_the_benchmark_and_the_benchmarks_does_not():
    a = Params()
    b = Params.model_validate({"benchmark": {"seeds": [0, 1]}})
    assert params_hash(a) == params_hash(b)
    assert params_hash(a, benchmark=True) != params_hash(b, benchmark=True)
    # benchmark.budget, added later, is in the benchmark's hash only when it names a section
    budget = Params.model_validate({"benchmark": {"budget": {"irl": 3}}})
    assert params_hash(budget) == params_hash(a) and params_hash(budget, benchmark=True) != params_hash(a, True)


@pytest.mark.parametrize("bench, match", [
    ({"folds": {"x": {"test": ["students001"], "train": ["students001", "students003"]}}},
     r"benchmark.folds.x\n.*scene\(s\) \['students001'\] both in test and in train"),
    ({"folds": {"a-b": {"test": ["students001"], "train": ["students003"]}}}, r"benchmark.folds.a-b"),
    ({"folds": {}}, r"benchmark.folds"),
    ({"folds": {"x": {"test": ["students001"]}}}, r"benchmark.folds.x.train"),
    ({"methods": ["irl_risk", "orca"]}, r"benchmark.methods"),
    ({"methods": ["rl_risk"]}, r"reference: 'irl_risk' is not in benchmark.methods"),
    ({"budget": {"rl": 5}}, r"benchmark.budget\n.*unknown trainer section\(s\) \['rl'\]; expected some of \['irl', "
                            r"'bc', 'gail', 'airl'\] \(each one's budget: irl.iterations, bc.epochs"),
    ({"budget": {"gail": 0}}, r"benchmark.budget.gail\n.*greater than or equal to 1"),
    ({"budget": {"irl": 1.5}}, r"benchmark.budget.irl"),
])
def test_a_bad_benchmark_section_is_named(bench, match):
    with pytest.raises(ValueError, match=match):
        Params.model_validate({"benchmark": bench})


def test_a_fold_that_cannot_run_fails_where_its_stage_starts_naming_the_key():
    trimmed = Params.model_validate({"features": {"scenes": ["students003"]}})   # a main run that needs no more
    with pytest.raises(InputError, match=r"benchmark.folds.eth.train: \['seq_hotel', 'students001'.* must also be "
                                         r"in features.scenes"):
        trimmed.fold("eth")
    unregistered = Params.model_validate({"benchmark": {"folds": {"x": {"test": ["mine"], "train": ["students003"]}}}})
    with pytest.raises(InputError, match=r"benchmark.folds.x.test: scene\(s\) \['mine'\] not registered"):
        unregistered.fold("x")
    with pytest.raises(InputError, match=r"unknown benchmark fold 'etj'; benchmark.folds has \['eth', 'hotel'"):
        Params().fold("etj")
    no_sets = Params.model_validate({"features": {"sets": ["risk"]}, "train": {"methods": ["irl_risk"]}})
    with pytest.raises(InputError, match=r"benchmark.methods: \['irl_risk_ttc_nc', 'irl_sam_gc'\] read feature "
                                         r"set\(s\) \['risk_ttc', 'sam_gc'\]"):
        no_sets.fold("eth")


def test_the_fold_axis_of_stage_addresses():
    assert stage_values("bench_train@zara1-irl_risk-2") == {"fold": "zara1", "method": "irl_risk", "seed": "2"}
    assert stage_values("bench_evaluate_baseline@univ-orca_k10") == {"fold": "univ", "method": "orca_k10"}
    assert stage_values("bench_method_params@eth") == {"fold": "eth"}
    for bad in ("bench_train@a-b-irl_risk-0", "bench_select@eth", "bench_dataset@x;rm"):
        with pytest.raises(StageAddressError):
            stage_values(bad)


def test_the_cli_names_an_unknown_fold(tmp_path):
    result = CliRunner().invoke(app, ["method-params", "--fold", "nowhere", "--out", str(tmp_path / "mp")])
    assert result.exit_code == 2 and "unknown benchmark fold 'nowhere'" in result.output
    assert not (tmp_path / "mp").exists()
