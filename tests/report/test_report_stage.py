"""The report stage end to end on a synthetic data tree (tests/report/conftest.py)."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest
from report_fixtures import BASELINES, DATASETS, FAILING, LEARNED, write_tree

from pipeline import report as stage
from socialnav.config import Params
from socialnav.errors import InputError
from socialnav.io import check_json_digest, with_json_digest
from socialnav.report import figures
from socialnav.report.markdown import SECTIONS
from socialnav.report.seeds import metric_bounds, seed_interval

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
CELL = re.compile(r"^(-?\d+\.\d+)(?: \[(-?\d+\.\d+), (-?\d+\.\d+)\])?(?: ⟨(-?\d+\.\d+), (-?\d+\.\d+)⟩)?$")


def seed_stat(m: dict, key: str):
    """What a learned row prints for the metrics.json entry ``m``: the t intervals over its seeds' means."""
    return seed_interval([float(v) for v in m["per_seed"].values()], 0.95, metric_bounds(key))


def tables_under(md: str, heading: str) -> list[list[dict[str, str]]]:
    """The markdown tables of the section that starts with ``heading`` (up to the next heading of that level)."""
    level = heading.split()[0]
    start = md.index(heading + "\n")
    rest = md[start + len(heading):]
    nxt = re.search(rf"^{level} ", rest, flags=re.M)
    body = rest[: nxt.start()] if nxt else rest
    tables, current = [], []
    for line in body.splitlines() + [""]:
        if line.startswith("|"):
            current.append([c.strip() for c in line.strip().strip("|").split(" | ")])
        elif current:
            header, rows = current[0], current[2:]
            tables.append([dict(zip(header, r)) for r in rows])
            current = []
    return tables


def dataset_rows(md: str, dataset: str) -> dict[str, dict[str, str]]:
    """Method -> {header: cell} over every table of the dataset's results section."""
    rows: dict[str, dict[str, str]] = {}
    for table in tables_under(md, f"### {dataset}"):
        for r in table:
            if "Method" in r:
                rows.setdefault(r["Method"], {}).update(r)
    return rows


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """One full report, shared by the tests that only read it."""
    tree = write_tree(tmp_path_factory.mktemp("report"))
    tree.run()
    return tree


@pytest.fixture
def built(fake_tree):
    """A full report of its own, for the tests that change it."""
    tree = fake_tree()
    tree.run()
    return tree


def test_report_has_every_section_table_row_and_figure(report):
    out = report.out
    md = (out / "report.md").read_text()
    for section in SECTIONS:
        assert f"\n## {section}\n" in md
    for dataset in DATASETS:
        rows = dataset_rows(md.split("## The paper's claims")[0], dataset)
        assert set(rows) == set(LEARNED + BASELINES), dataset
    pngs = sorted((out / "figures").glob("*.png"))
    assert len(pngs) == 3 * len(DATASETS) + 2          # outcomes, orientation, drift per dataset + 2 training
    for p in pngs:
        data = p.read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 1000, p
        assert f"](figures/{p.name})" in md             # every figure is shown in the report
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md):
        assert (out / link).is_file(), link
    drift = pd.read_csv(out / "plots" / "drift.csv")
    assert list(drift.columns) == ["method", "dataset", "segment_frames", "drift_m", "lo", "hi"]
    assert len(drift) == len(LEARNED + BASELINES) * len(DATASETS) * 5
    training = pd.read_csv(out / "plots" / "training.csv")
    assert list(training.columns) == ["method", "seed", "iteration", "svf_diff"]
    assert len(training) == len(LEARNED) * 2 * 8
    assert (out / ".gitkeep").exists()                   # other files in reports/ are left alone
    assert not [p for p in out.iterdir() if p.name.startswith(".report")]   # no temp folders left


def test_report_is_self_contained_markdown(report):
    md = (report.out / "report.md").read_text()
    assert "http" not in md.lower()
    assert "<script" not in md.lower() and "<iframe" not in md.lower()
    assert "cdn" not in md.lower()


def test_numbers_equal_the_eval_metrics(report):
    md = (report.out / "report.md").read_text()
    summary = json.loads((report.out / "metrics.json").read_text())
    for dataset in DATASETS:
        rows = dataset_rows(md.split("## The paper's claims")[0], dataset)
        for method in LEARNED + BASELINES:
            src = json.loads((report.eval / method / dataset / "metrics.json").read_text())
            for name, m in src["metrics"].items():      # a learned row's mean is its seeds' mean
                expected = seed_stat(m, name).mean if method in LEARNED and m.get("per_seed") else m["mean"]
                assert summary[dataset][method][name] == expected, (dataset, method, name)
            assert summary[dataset][method]["n_episodes"] == src["n_episodes"]
            learned = method in LEARNED
            for header, key in (("Goal-reaching rate", "success"), ("Collision rate", "collided"),
                                ("Collisions / episode", "collisions"), ("Timeout rate", "timeout"),
                                ("Goal reached (any)", "goal_reached"),
                                ("Orientation change (deg/step)", "orientation_change_deg"),
                                ("Drift S_T=200 (m)", "drift_200"), ("Drift S_T=10 (m)", "drift_10"),
                                ("Path length ratio", "path_length_ratio"), ("Min. ped. distance (m)",
                                                                             "min_ped_distance"),
                                ("Intimate fraction", "intimate_fraction"),
                                ("Personal fraction", "personal_fraction")):
                cell = CELL.match(rows[method][header])
                assert cell, rows[method][header]
                m = src["metrics"][key]
                parsed = tuple(float(g) for g in cell.groups() if g is not None)
                if learned:        # the mean of the seeds' means, its t interval and the prediction interval
                    iv = seed_stat(m, key)
                    expected = (iv.mean, iv.lo, iv.hi, iv.pred_lo, iv.pred_hi)
                    text = f"{iv.mean:.3f} [{iv.lo:.3f}, {iv.hi:.3f}] ⟨{iv.pred_lo:.3f}, {iv.pred_hi:.3f}⟩"
                    assert iv.pred_lo <= iv.lo <= iv.mean <= iv.hi <= iv.pred_hi
                else:
                    expected = (m["mean"], m["boot_lo"], m["boot_hi"])
                    text = f"{m['mean']:.3f} [{m['boot_lo']:.3f}, {m['boot_hi']:.3f}]"
                assert parsed == pytest.approx(expected, abs=5.001e-4)   # printed to 3 decimals
                assert rows[method][header] == text
            assert rows[method]["CI"] == ("t over 2 seeds" if learned else "bootstrap")
    drift = pd.read_csv(report.out / "plots" / "drift.csv")
    row = drift[(drift.method == "irl_risk") & (drift.dataset == "zara") & (drift.segment_frames == 50)].iloc[0]
    src = json.loads((report.eval / "irl_risk" / "zara" / "metrics.json").read_text())["metrics"]["drift_50"]
    iv = seed_stat(src, "drift_50")
    assert (row.drift_m, row.lo, row.hi) == pytest.approx((iv.mean, iv.lo, iv.hi))


def claim_verdicts(md: str) -> dict[str, str]:
    (table,) = tables_under(md, "## The paper's claims")
    return {r["#"]: r["Verdict"] for r in table}


def test_claims_hold_on_a_run_that_reproduces_the_paper(report):
    verdicts = claim_verdicts((report.out / "report.md").read_text())
    assert set(verdicts) >= {"a", "b.1", "b.2", "c.1", "c.2", "c.3", "d.a", "d.d", "e"}
    assert all(v == "✅ holds" for v in verdicts.values()), verdicts


def test_claims_fail_on_a_run_that_contradicts_the_paper(fake_tree):
    tree = fake_tree(table=FAILING)
    tree.run()
    verdicts = claim_verdicts((tree.out / "report.md").read_text())
    for cid in ("a", "b.1", "b.2", "c.1", "c.2", "c.3", "d.a", "e"):
        assert verdicts[cid] == "❌ does not", cid


def test_missing_methods_and_datasets_are_not_run(fake_tree):
    tree = fake_tree(methods=["irl_sam_gc", "potential_field"], datasets=["students001"], seeds=(0,))
    tree.run()
    md = (tree.out / "report.md").read_text()
    rows = dataset_rows(md.split("## The paper's claims")[0], "students001")
    assert rows["irl_risk"]["Goal-reaching rate"] == "not run"
    assert rows["irl_sam_gc"]["CI"] == "bootstrap"     # one seed: the bootstrap interval
    assert "Not run: no method has results on zara." in md
    assert "irl_risk on zara" in md.split("## Not run")[1]
    verdicts = claim_verdicts(md)
    assert verdicts["a"] == verdicts["c.1"] == verdicts["d.d"] == "— not measurable"
    assert len(list((tree.out / "figures").glob("*.png"))) == 3 + 2   # one dataset + SVF and goal-rate curves


def test_missing_eval_folder_is_an_input_error(fake_tree):
    tree = fake_tree()
    with pytest.raises(InputError, match="evaluation folder not found"):
        stage.run(Params(), eval_dir=tree.root / "nowhere", models=tree.models, recordings=tree.recordings,
                  scenes=tree.scenes, out=tree.out)


def test_malformed_metrics_file_names_the_file(fake_tree):
    tree = fake_tree(methods=["irl_risk"], datasets=["students001"])
    bad = tree.eval / "irl_risk" / "students001" / "metrics.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match=re.escape(str(bad))):
        tree.run()


def test_a_hand_edited_metrics_file_is_refused_by_the_report(fake_tree):
    tree = fake_tree(methods=["potential_field"], datasets=["students001"])
    src = tree.eval / "potential_field" / "students001" / "metrics.json"
    obj = json.loads(src.read_text())
    obj["metrics"]["success"]["mean"] = 0.999                   # the digest is left as it was
    src.write_text(json.dumps(obj, indent=2))
    with pytest.raises(InputError, match=re.escape(f"{src}: content does not match its content_sha256")
                       + ".*evaluate_baseline@potential_field-students001"):
        tree.run()
    assert not (tree.out / "summary.md").exists()


def test_missing_models_recordings_and_scenes_are_tolerated(fake_tree):
    tree = fake_tree(methods=["irl_risk", "potential_field"], datasets=["students001"])
    tree.models, tree.recordings, tree.scenes = (tree.root / "none1", tree.root / "none2", tree.root / "none3")
    tree.run()
    md = (tree.out / "report.md").read_text()
    assert "No training history found" in md and "No recordings index found" in md and "not parsed" in md


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_failure_midway_leaves_the_previous_report_untouched(built, monkeypatch):
    before = snapshot(built.out)
    src = built.eval / "irl_risk" / "students001" / "metrics.json"
    obj = check_json_digest(json.loads(src.read_text()), src, "-")
    obj["metrics"]["success"]["mean"] = 0.123
    src.write_text(json.dumps(with_json_digest(obj)))        # a new evaluation, not a hand edit

    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(figures, "drift_figure", boom)   # after the first figures, before report.md
    with pytest.raises(RuntimeError, match="disk full"):
        built.run()
    assert snapshot(built.out) == before
    assert sorted(os.listdir(built.out)) == sorted([".gitkeep", "figures", "metrics.json", "plots", "report.md",
                                                    "summary.md"])


def test_install_rolls_back_when_a_move_fails(built, monkeypatch, tmp_path):
    before = snapshot(built.out)
    new = tmp_path / "new"
    for name in ("figures", "plots"):
        (new / name).mkdir(parents=True)
        (new / name / "x.txt").write_text("new")
    (new / "report.md").write_text("new")
    (new / "metrics.json").write_text("{}")
    real = os.replace
    calls = {"n": 0}

    def flaky(src, dst):
        calls["n"] += 1
        if calls["n"] == 6:          # old plots backed up... new plots moving in: fail
            raise OSError("interrupted")
        return real(src, dst)

    monkeypatch.setattr(stage.os, "replace", flaky)
    with pytest.raises(OSError, match="interrupted"):
        stage.install(new, built.out)
    monkeypatch.setattr(stage.os, "replace", real)
    assert snapshot(built.out) == before


def test_recording_links_resolve_from_the_report(report):
    md = (report.out / "report.md").read_text()
    section = md.split("## Recordings")[1].split("## Not run")[0]
    links = re.findall(r"\]\((\.\./[^)]+\.rrd)\)", section)
    assert links and all((report.out / link).resolve().is_file() for link in links)
    for dataset in DATASETS:
        tables = tables_under(section.replace(f"### {dataset}", f"### {dataset}", 1), f"### {dataset}")
        assert len(tables) == 3
        for t in tables:
            assert 1 <= len(t) <= Params().report.recordings_per_kind
            assert len({r["Method"] for r in t}) == len(t)          # at most one per method
            assert all(r["Open"].startswith("`socialnav view --dataset ") for r in t)


def test_cli_report_command(fake_tree, tmp_path):
    from typer.testing import CliRunner

    from pipeline.cli import app

    tree = fake_tree(methods=["irl_risk", "potential_field"], datasets=["students001"])
    params = tmp_path / "params.yaml"
    params.write_text("report:\n  recordings_per_kind: 1\n")
    res = CliRunner().invoke(app, ["report", "--eval", str(tree.eval), "--models", str(tree.models),
                                   "--recordings", str(tree.recordings), "--scenes", str(tree.scenes),
                                   "--out", str(tree.out), "--params", str(params)])
    assert res.exit_code == 0, res.output
    assert (tree.out / "report.md").is_file()
    res = CliRunner().invoke(app, ["report", "--eval", str(tmp_path / "missing"), "--out", str(tree.out),
                                   "--params", str(params)])
    assert res.exit_code == 2 and "evaluation folder not found" in res.output


def test_extra_method_folders_are_reported(fake_tree):
    tree = fake_tree(methods=["irl_risk", "irl_risk_ext"], datasets=["students001"],
                     table={"irl_risk_ext": (0.65, 0.09, 1.9, 0.9)})
    tree.run()
    md = (tree.out / "report.md").read_text()
    rows = dataset_rows(md.split("## The paper's claims")[0], "students001")
    assert rows["irl_risk_ext"]["Goal-reaching rate"].startswith("0.650 [")
    assert rows["irl_risk_ext"]["CI"] == "t over 2 seeds"
    assert json.loads((tree.out / "metrics.json").read_text())["students001"]["irl_risk_ext"]["success"] == 0.65


def test_the_summary_table_is_what_readme_shows(report, tmp_path):
    # reports/summary.md: success / collided / deg per step on the held-out datasets (not students003, the
    # training scene), learned methods with their interval and each seed's success, baselines their mean.
    summary = (report.out / "summary.md").read_text()
    (table,) = tables_under("# s\n" + summary, "# s")
    rows = {r["method"].strip("`"): r for r in table}
    assert list(rows) == LEARNED + BASELINES
    assert set(table[0]) == {"method"} | {f"{d} {c}" for d in ("students001", "zara")
                                          for c in ("success", "collided", "deg/step")}
    metrics = json.loads((report.eval / "irl_risk" / "students001" / "metrics.json").read_text())["metrics"]
    s = metrics["success"]
    iv = seed_stat(s, "success")
    assert rows["irl_risk"]["students001 success"] == (f"{iv.mean:.3f} [{iv.lo:.3f}, {iv.hi:.3f}] "
                                                       f"⟨{iv.pred_lo:.3f}, {iv.pred_hi:.3f}⟩ "
                                                       f"({s['per_seed']['0']:.3f} / {s['per_seed']['1']:.3f})")
    pf = json.loads((report.eval / "potential_field" / "zara" / "metrics.json").read_text())["metrics"]
    assert rows["potential_field"]["zara collided"] == f"{pf['collided']['mean']:.3f}"
    # In report.md's results, the comparisons with the same numbers: those whose methods ran (no GAIL / AIRL / BC
    # here); README's summary has the orders instead.
    rl = json.loads((report.eval / "rl_risk" / "students001" / "metrics.json").read_text())["metrics"]
    md = (report.out / "report.md").read_text()
    bullets = [ln for ln in md.splitlines() if ln.startswith("- the ")]
    assert len(bullets) == 2 and "gail" not in summary
    assert not any(ln.startswith("- the ") for ln in summary.splitlines())
    # The orders of success against the references that ran, per held-out dataset, from the same seeds.
    orders = [ln for ln in summary.splitlines() if ", against `" in ln]
    assert [ln.split(",")[0] for ln in orders if "`potential_field` (" in ln] == ["- students001", "- zara"]
    assert bullets[0].startswith("- the learned reward against a hand-made one, all else equal "
                                 "(`irl_risk` / `rl_risk`): "
                                 f"students001 {iv.mean:.3f} / {rl['success']['mean']:.3f} (collided "
                                 f"{seed_stat(metrics['collided'], 'collided').mean:.3f} / "
                                 f"{rl['collided']['mean']:.3f}); zara ")
    assert "(`irl_risk` / `potential_field`)" in bullets[1]
    # socialnav readme puts it between README's markers, and --check says whether they agree.
    from typer.testing import CliRunner

    from pipeline.cli import app

    readme = tmp_path / "README.md"
    readme.write_text("# x\n\nintro\n\n<!-- results:begin -->\nold numbers\n<!-- results:end -->\n\nmore\n")
    args = ["readme", "--summary", str(report.out / "summary.md"), "--readme", str(readme)]
    assert CliRunner().invoke(app, args + ["--check"]).exit_code == 1
    assert CliRunner().invoke(app, args).exit_code == 0
    text = readme.read_text()
    assert text.startswith("# x\n\nintro\n\n<!-- results:begin -->\n" + summary) and text.endswith(
        "<!-- results:end -->\n\nmore\n") and "old numbers" not in text
    assert CliRunner().invoke(app, args + ["--check"]).exit_code == 0
    readme.write_text("# no markers\n")
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2 and "expected the markers" in result.output


def test_the_learned_rewards_at_high_and_low_risk_are_tabled(report):
    md = (report.out / "report.md").read_text()
    tables = [t for t in tables_under(md, "### students001") if t and "Reward, high-risk states" in t[0]]
    assert len(tables) == 1
    rows = {r["Method"]: r for r in tables[0]}
    assert set(rows) == {"irl_risk", "irl_sam_gc", "irl_vasquez_f1_gc", "irl_vasquez_f3_gc"}   # learned rewards only
    metrics = json.loads((report.eval / "irl_risk" / "students001" / "metrics.json").read_text())["metrics"]
    assert rows["irl_risk"]["Reward, high-risk states"].startswith(f"{metrics['reward_high_risk']['mean']:.3f} [")


def test_the_comparisons_find_the_scheduled_potential_field_and_skip_what_did_not_run():
    from types import SimpleNamespace

    from socialnav.report.summary import comparisons

    def result(success, collided):
        stats = {"success": SimpleNamespace(mean=success), "collided": SimpleNamespace(mean=collided)}
        return SimpleNamespace(stat=stats.get)

    results = {("irl_risk", "a"): result(0.5, 0.25), ("potential_field_k10", "a"): result(0.75, 0.125),
               ("potential_field", "a"): result(1.0, 0.0), ("bc_risk", "a"): result(0.0625, 0.5),
               ("irl_risk_ttc", "a"): result(0.625, 0.125), ("irl_risk_ttc_nc", "b"): result(0.875, 0.0)}
    inp = SimpleNamespace(methods=["irl_risk", "bc_risk", "potential_field", "potential_field_k10", "orca_k10",
                                   "potential_field_kx", "irl_risk_ttc", "irl_risk_ttc_nc"],
                          result=lambda m, d: results.get((m, d)))
    assert comparisons(inp, ["a", "b"]) == [
        "- learning from the same demonstrations: MEDIRL, GAIL, AIRL, behaviour cloning (`irl_risk` / `bc_risk`): "
        "a 0.500 / 0.062 (collided 0.250 / 0.500); b — / — (collided — / —)",
        "- the paper's method against the potential field on the same schedule, and deciding every frame "
        "(`irl_risk` / `potential_field_k10` / `potential_field`): a 0.500 / 0.750 / 1.000 (collided 0.250 / 0.125 / "
        "0.000); b — / — / — (collided — / — / —)",
        "- the paper's features against ones that see the time to contact, the same MEDIRL on every "
        "demonstration and on those without contact (best goal rate kept), and the potential field on the same "
        "schedule (`irl_risk` / `irl_risk_ttc` / `irl_risk_ttc_nc` / `potential_field_k10`): a 0.500 / 0.625 / — / "
        "0.750 (collided 0.250 / 0.125 / — / 0.125); b — / — / 0.875 / — (collided — / — / 0.000 / —)"]
    assert comparisons(SimpleNamespace(methods=["irl_risk"], result=lambda m, d: None), ["a"]) == []


def test_the_blame_and_shared_metrics_are_tabled(report):
    md = (report.out / "report.md").read_text()
    tables = tables_under(md, "### students001")
    (blame,) = [t for t in tables if t and "Caused by the agent" in t[0]]
    (shared,) = [t for t in tables if t and "SPL" in t[0]]
    assert {r["Method"] for r in blame} == {r["Method"] for r in shared} == set(LEARNED + BASELINES)
    for method in ("irl_risk", "potential_field"):
        m = json.loads((report.eval / method / "students001" / "metrics.json").read_text())["metrics"]
        row = next(r for r in blame if r["Method"] == method)
        assert row["Caused by the agent"].startswith(f"{m['collided_by_agent']['mean']:.3f} [")
        assert row["Caused by a pedestrian"].startswith(f"{m['collided_by_pedestrian']['mean']:.3f} [")
        assert row["Agent's part of the collision rate"] == "0.60"          # 0.6 · collided / collided
        row = next(r for r in shared if r["Method"] == method)
        for header, key, digits in (("SPL", "spl", 3), ("Col-II (0.2 m)", "col_ii", 3),
                                    ("Min. time to collision (s)", "min_ttc_s", 2),
                                    ("Mean jerk (m/s³)", "jerk_mean", 1), ("Timeout rate", "timeout", 3),
                                    ("ADE 4.8 s (m)", "ade", 3)):
            assert row[header].startswith(f"{m[key]['mean']:.{digits}f} ["), (method, header)


def test_runs_without_the_shared_metrics_leave_their_tables_out():
    from socialnav.report.tables import blame_table

    old = SimpleNamespace(stat=lambda key: None, mean=lambda key: None)
    assert blame_table({"orca": old, "irl_risk": None}) is None


def test_both_protocols_are_set_side_by_side_with_their_differences(fake_tree):
    # Two methods were also evaluated against the reactive crowd (crowd_reactive/ inside their folders), one on
    # students001 only: the table shows each under both crowds, the differences by hand, and metrics.json has them.
    tree = fake_tree(methods=["irl_risk", "potential_field"], datasets=["students001", "zara"])
    compared = {("irl_risk", "students001"): {"success": 0.75, "collided": 0.125, "collided_by_agent": 0.0625,
                                              "collided_by_pedestrian": 0.0625},
                ("potential_field", "students001"): {"success": 0.5, "collided": 0.25, "collided_by_agent": 0.25,
                                                     "collided_by_pedestrian": 0.0}}
    main = {k: json.loads((tree.eval / k[0] / k[1] / "metrics.json").read_text())["metrics"] for k in compared}
    for (method, dataset), means in compared.items():
        folder = tree.eval / method / dataset / "crowd_reactive"
        folder.mkdir()
        json.dump(with_json_digest({"method": method, "dataset": dataset, "n_episodes": 6, "n_rows": 6,
                                    "seeds": [0], "metrics": {k: {"mean": v, "boot_lo": None, "boot_hi": None,
                                                                  "seed_lo": None, "seed_hi": None, "n_seeds": 1}
                                                              for k, v in means.items()}}),
                  (folder / "metrics.json").open("w"))
    tree.run()
    md = (tree.out / "report.md").read_text()
    (table,) = [t for t in tables_under(md, "### students001") if t and "Δ success" in t[0]]
    assert [(r["Method"], r["Crowd"]) for r in table] == [("irl_risk", "replay"), ("", "reactive"),
                                                          ("potential_field", "replay"), ("", "reactive")]
    for i, method in ((1, "irl_risk"), (3, "potential_field")):
        want = compared[method, "students001"]
        assert table[i]["Success"] == f"{want['success']:.3f}"
        assert table[i]["Δ success"] == f"{want['success'] - main[method, 'students001']['success']['mean']:+.3f}"
        assert table[i]["Δ collided"] == f"{want['collided'] - main[method, 'students001']['collided']['mean']:+.3f}"
        assert table[i]["by agent"] == f"{want['collided_by_agent']:.3f}"
        assert table[i - 1]["Success"].startswith(f"{main[method, 'students001']['success']['mean']:.3f} [")
    assert not [t for t in tables_under(md, "### zara") if t and "Δ success" in t[0]]   # none compared there
    summary = json.loads((tree.out / "metrics.json").read_text())
    assert summary["students001"]["potential_field"]["crowd_reactive"] == compared["potential_field", "students001"]
    assert "crowd_reactive" not in summary["zara"]["irl_risk"]
