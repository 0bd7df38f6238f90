"""`socialnav profile`: a profile's values written into params.yaml, everything else (comments too) kept."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from pipeline.cli import app
from socialnav.config import load_params

REPO = Path(__file__).resolve().parents[2]


def _apply(tmp_path, profile_text: str | None = None, profile: Path | None = None):
    params = tmp_path / "params.yaml"
    params.write_text((REPO / "params.yaml").read_text())
    if profile is None:
        profile = tmp_path / "profile.yaml"
        profile.write_text(profile_text)
    return CliRunner().invoke(app, ["profile", str(profile), "-p", str(params)]), params


def test_the_paper_profile(tmp_path):
    result, params = _apply(tmp_path, profile=REPO / "profiles" / "paper.yaml")
    assert result.exit_code == 0, result.output
    p = load_params(params)
    assert p.train.seeds == list(range(21)) and len(p.train.methods) == 5 and "irl_risk_ext" not in p.train.methods
    assert p.record.episodes == "all" and p.record.seeds == [0, 1, 2]
    assert p.eval.baselines == load_params(REPO / "params.yaml").eval.baselines     # every baseline, unchanged
    before, after = (REPO / "params.yaml").read_text().splitlines(), params.read_text().splitlines()
    assert len(before) == len(after)
    changed = [(a, b) for a, b in zip(before, after) if a != b]
    assert len(changed) == 4 and all(a.split("#")[1:] == b.split("#")[1:] for a, b in changed)   # comments kept
    # (record.episodes is already all)
    again, _ = _apply(tmp_path, profile=REPO / "profiles" / "paper.yaml")        # the same, applied once more
    assert again.exit_code == 0


def test_the_benchmark_profile_with_every_learned_method_of_the_main_run(tmp_path):
    result, params = _apply(tmp_path, profile=REPO / "profiles" / "benchmark_all.yaml")
    assert result.exit_code == 0, result.output
    p, shipped = load_params(params), load_params(REPO / "params.yaml")
    assert p.benchmark.methods == shipped.train.methods and p.benchmark.folds == shipped.benchmark.folds
    hour = load_params(_apply(tmp_path, profile=REPO / "profiles" / "benchmark_hour.yaml")[1])
    def cut(b):
        return b.pool_sample, b.budget, b.updates_per_iter
    assert cut(p.benchmark) == cut(hour.benchmark) == (215, {"irl": 30}, {"irl": 10})   # the hour's budget


def test_a_multi_line_value_and_a_nested_key(tmp_path):
    result, params = _apply(tmp_path, "eval:\n  baselines: [orca]\nbaselines:\n  orca:\n    time_horizon: 3.0\n")
    assert result.exit_code == 0, result.output
    p = load_params(params)
    assert p.eval.baselines == ["orca"] and p.baselines.orca.time_horizon == 3.0
    assert p.baselines.potential_field == load_params(REPO / "params.yaml").baselines.potential_field


def test_bad_profiles_change_nothing(tmp_path):
    for text, message in (("train:\n  seedz: [1]\n", "params.yaml has no key train.seedz"),
                          ("train:\n  seeds: [1, 1]\n", "does not validate"),
                          ("[1, 2]\n", "expected a mapping")):
        result, params = _apply(tmp_path, text)
        assert result.exit_code == 2 and message in result.output, result.output
        assert params.read_text() == (REPO / "params.yaml").read_text()


def test_a_map_merges_key_by_key_unless_replaced_whole(tmp_path):
    merged, params = _apply(tmp_path, "eval:\n  datasets:\n    zara: [crowds_zara01]\n")
    assert merged.exit_code == 0, merged.output
    assert load_params(params).eval.datasets == {"students001": ["students001"], "zara": ["crowds_zara01"],
                                                 "students003": ["students003"]}
    replaced, params = _apply(tmp_path, "eval:\n  datasets:\n    _replace: true\n    zara: [crowds_zara01]\n")
    assert replaced.exit_code == 0, replaced.output
    assert load_params(params).eval.datasets == {"zara": ["crowds_zara01"]}
    assert "  baselines: [potential_field" in params.read_text()              # the keys after it are intact
    bad, _ = _apply(tmp_path, "eval:\n  datasets:\n    _replace: yes please\n")
    assert bad.exit_code == 2 and "eval.datasets._replace: expected true" in bad.output, bad.output


def test_the_hour_benchmark_profile_merges_into_a_map_written_on_its_key_s_line(tmp_path):
    result, params = _apply(tmp_path, profile=REPO / "profiles" / "benchmark_hour.yaml")
    assert result.exit_code == 0, result.output
    p, shipped = load_params(params), load_params(REPO / "params.yaml")
    assert shipped.benchmark.budget == {} and p.benchmark.budget == {"irl": 30}
    assert shipped.benchmark.updates_per_iter == {} and p.benchmark.updates_per_iter == {"irl": 10}
    assert p.benchmark.pool_sample == 215 and p.benchmark.methods == shipped.benchmark.methods
    assert (p.fold("eth").irl.iterations, p.fold("eth").irl.rl_updates_per_iter) == (30, 10)
    assert p.irl == shipped.irl                                                       # the main run's, untouched
    line = next(ln for ln in params.read_text().splitlines() if ln.startswith("  budget:"))
    assert line.startswith("  budget: {irl: 30}          # trainer section")          # its comment kept, in its column
    # A key merges into the inline map: the keys already there stay.
    _, params = _apply(tmp_path, "benchmark:\n  budget:\n    bc: 3\n")
    text = params.read_text()
    assert "  budget: {bc: 3}" in text
    params.write_text(text.replace("  budget: {bc: 3}", "  budget: {bc: 3, gail: 2}"))
    again = CliRunner().invoke(app, ["profile", str(tmp_path / "profile.yaml"), "-p", str(params)])
    assert again.exit_code == 0, again.output
    assert load_params(params).benchmark.budget == {"bc": 3, "gail": 2}
    # A scalar is no map to merge into.
    bad, params = _apply(tmp_path, "benchmark:\n  pool_sample:\n    irl: 3\n")
    assert bad.exit_code == 2 and "benchmark.pool_sample has no keys below it" in bad.output, bad.output
    assert params.read_text() == (REPO / "params.yaml").read_text()


def test_a_block_sequence_at_its_keys_indent_is_replaced_whole(tmp_path):
    from socialnav.params_edit import set_value

    lines = ["benchmark:\n", "  seeds:\n", "  - 0\n", "  - 1\n", "  reference: irl_risk\n"]
    assert set_value(lines, ("benchmark", "seeds"), [2, 3], tmp_path) == [
        "benchmark:\n", "  seeds: [2, 3]\n", "  reference: irl_risk\n"]
