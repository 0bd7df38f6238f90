"""The report's reading of the reward probe (``socialnav.report.reward_probe``): contrasts across seeds, the
table, metrics.json's values, and a malformed file refused with its key."""

from __future__ import annotations

import json

import pytest

from socialnav.errors import InputError
from socialnav.report.reward_probe import Spread, load_reward_probe, probe_metrics, probe_table


def _seed(soon, clear, high, free, std):
    return {"ttc_soon": soon, "ttc_clear": clear, "risk_high": high, "risk_free": free, "std": std}


PROBE = {"groups": "risk_ttc", "methods": {
    # Contrasts soon − clear: −0.3, −0.2, −0.1 (mean −0.2, sd 0.1: lower beyond the spread); scaled by std 0.5,
    # 0.5, 0.25: −0.6, −0.4, −0.4. φ_R: 0.1, 0.0, −0.1.
    "irl_risk_ttc_nc": {"feature_set": "risk_ttc", "datasets": {"a": {
        "n": {"ttc_soon": 12, "ttc_clear": 300, "risk_high": 40, "risk_free": 320},
        "seeds": {"2": _seed(0.0, 0.1, 0.0, 0.1, 0.25), "0": _seed(-0.5, -0.2, 0.2, 0.1, 0.5),
                  "1": _seed(0.25, 0.45, 0.5, 0.5, 0.5)}}}},
    # One seed, an empty ttc_soon group: no ttc contrast.
    "irl_risk": {"feature_set": "risk", "datasets": {"a": {
        "n": {"ttc_soon": 0, "ttc_clear": 5, "risk_high": 1, "risk_free": 4},
        "seeds": {"0": _seed(None, 0.2, 0.5, 0.25, 0.1)}}}},
}}


def _probe(tmp_path, obj=PROBE):
    path = tmp_path / "reward_probe.json"
    path.write_text(json.dumps(obj))
    return load_reward_probe(path)


def test_the_spread_across_seeds_and_its_verdict():
    s = Spread.of([-0.3, -0.2, -0.1])
    assert (s.mean, s.sd, s.verdict()) == (pytest.approx(-0.2), pytest.approx(0.1), "lower")
    assert Spread.of([0.1, -0.1]).verdict() == "within spread"
    assert Spread.of([0.3, 0.2, None]).verdict() == "higher"
    assert Spread.of([-0.5]).verdict() == "one seed" and Spread.of([None]) is None


def test_the_table_and_the_metrics_of_a_known_probe(tmp_path):
    probe = _probe(tmp_path)
    table = probe_table(probe, ["irl_risk", "bc_risk", "irl_risk_ttc_nc"], "a").splitlines()
    assert table[2] == "| irl_risk | — | — | — | — | +0.250 | 0 / 5 / 1 |"
    assert table[3] == ("| irl_risk_ttc_nc | -0.300 / -0.200 / -0.100 | -0.200 ± 0.100 | -0.47 ± 0.12 | lower | "
                        "+0.000 ± 0.100 | 12 / 300 / 40 |")
    assert probe_table(probe, ["irl_risk"], "b") is None
    m = probe_metrics(probe)["a"]
    assert m["irl_risk_ttc_nc"] == pytest.approx({"ttc_contrast": -0.2, "ttc_contrast_sd": 0.1,
                                                  "ttc_contrast_scaled": -1.4 / 3, "risk_contrast": 0.0,
                                                  "risk_contrast_sd": 0.1})
    assert m["irl_risk"] == pytest.approx({"risk_contrast": 0.25})


@pytest.mark.parametrize(("edit", "message"), [
    (lambda p: p["methods"]["irl_risk"]["datasets"]["a"]["seeds"]["0"].update(std="wide"), r"'std'"),
    (lambda p: p["methods"]["irl_risk"]["datasets"]["a"].pop("n"), r"'n'"),
    (lambda p: p.pop("groups"), r"'groups'"),
])
def test_a_malformed_probe_is_refused_naming_the_file_and_key(tmp_path, edit, message):
    bad = json.loads(json.dumps(PROBE))
    edit(bad)
    with pytest.raises(InputError, match=rf"reward_probe.json: .*{message}"):
        _probe(tmp_path, bad)


def test_the_report_tables_the_probe_under_its_dataset_and_puts_it_in_metrics_json(tmp_path):
    from report_fixtures import BASELINES, DATASETS, LEARNED, write_tree

    from pipeline.report import run
    from socialnav.config import Params

    tree = write_tree(tmp_path / "tree")
    probed = json.loads(json.dumps(PROBE["methods"]["irl_risk_ttc_nc"]))
    probed["datasets"] = {DATASETS[0]: probed["datasets"]["a"]}
    path = tmp_path / "reward_probe.json"
    path.write_text(json.dumps({"groups": "risk_ttc", "methods": {LEARNED[0]: probed}}))
    params = Params.model_validate({"train": {"methods": LEARNED}, "eval": {"baselines": BASELINES}})
    run(params, eval_dir=tree.eval, models=tree.models, recordings=tree.recordings, scenes=tree.scenes,
        out=tree.out, reward_probe=path)
    md = (tree.out / "report.md").read_text()
    first, second = md.index(f"### {DATASETS[0]}"), md.index(f"### {DATASETS[1]}")
    assert first < md.index("**The learned reward on the demonstrations**") < second
    assert md.count("**The learned reward on the demonstrations**") == 1
    assert f"| {LEARNED[0]} | -0.300 / -0.200 / -0.100 | -0.200 ± 0.100 |" in md
    metrics = json.loads((tree.out / "metrics.json").read_text())
    assert metrics[DATASETS[0]][LEARNED[0]]["reward_on_demonstrations"]["ttc_contrast"] == pytest.approx(-0.2)
    assert "reward_on_demonstrations" not in metrics[DATASETS[1]][LEARNED[0]]
