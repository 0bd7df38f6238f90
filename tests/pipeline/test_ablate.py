"""`socialnav ablate`: overrides are validated like params.yaml, a tiny sweep writes one row per run and dataset."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from pipeline.cli import app
from pipeline.tools.ablate import COLUMNS, apply_overrides, markdown, read_table, row_line
from socialnav.artifacts import ScenesFolder
from socialnav.config import Params
from socialnav.errors import InputError


def test_overrides_are_typed_validated_and_swap_the_discount():
    p = apply_overrides(Params(), ["env.control_every=5", "irl.reward_optimizer=adam", "rl.gamma=0.9"])
    assert p.env.control_every == 5 and p.irl.reward_optimizer == "adam"
    assert p.rl.gamma == 0.9 and p.rl.horizon_s is None            # an explicit gamma replaces the horizon
    assert apply_overrides(p, ["rl.horizon_s=4"]).rl.discount(0.2) == pytest.approx(0.95)
    for bad, match in (("env.control_every", "section.key=value"), ("nope.x=1", "unknown section"),
                       ("data.fps=10", "does not read data .the scenes come parsed"),
                       ("eval.max_peds=3", "give --max-eval-peds"), ("train.seeds=[4]", "give --seed"),
                       ("env.contol_every=5", "contol_every"), ("env.control_every=0", "control_every")):
        with pytest.raises(InputError, match=match):
            apply_overrides(Params(), [bad])
    with pytest.raises(InputError, match="env.control_every is given twice in one variant"):
        apply_overrides(Params(), ["env.control_every=5", "irl.iterations=2", "env.control_every=10"])


@pytest.mark.slow
def test_tiny_sweep_writes_rows_and_a_table(tmp_path, real_scene_factory):
    scenes = tmp_path / "scenes"
    for name in ("students003", "students001"):
        ScenesFolder(scenes).save(real_scene_factory(name))
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump({"train": {"max_peds": 4}, "irl": {"iterations": 1, "rl_updates_per_iter": 1,
                                                                      "reward_hidden": 8}, "rl": {"hidden": 8}}))
    variants = tmp_path / "v.yaml"
    variants.write_text(yaml.safe_dump({"k5": ["env.control_every=5"], "k10": [], "k10_longer": ["irl.iterations=2"],
                                        "k10_goal": ["train.select_by=goal_rate"]}))
    out = tmp_path / "a.tsv"
    args = ["ablate", "--variants", variants, "--method", "irl_risk", "--seed", 0, "--seed", 1, "--dataset",
            "students001", "--scenes", scenes, "--work", tmp_path / "runs", "--out", out, "--workers", 1,
            "--max-eval-peds", 3, "--params", params]
    r = CliRunner().invoke(app, [str(a) for a in args])
    assert r.exit_code == 0, r.output
    rows = read_table(out)
    assert list(rows.columns) == list(COLUMNS) and len(rows) == 8       # 4 variants x 2 seeds x 1 dataset
    assert set(rows["variant"]) == {"k5", "k10", "k10_longer", "k10_goal"} and rows["success"].between(0, 1).all()
    # k10, k10_goal and k10_longer train the same way: one run per seed, extended to 2 iterations by k10_longer,
    # while k10 still selects among its own 0 ... 1.
    runs = sorted(p.parent.parent.parent.name for p in (tmp_path / "runs").glob("*/irl_risk/seeds/seed_0"))
    assert len(runs) == 2
    by = rows.set_index(["variant", "seed"])
    assert (by.loc["k10", "best_iteration"] <= 1).all() and (by.loc["k10_longer", "best_iteration"] <= 2).all()
    assert (by["train_s"] > 0).all()
    ckpts = {p.name for p in (tmp_path / "runs").glob("*/irl_risk/seeds/seed_*/checkpoints/iter_*.pt")}
    assert ckpts == {"iter_0.pt", "iter_1.pt", "iter_2.pt"}        # k10_longer extended the shared runs to 2
    assert rows["reward_high_risk"].notna().any() or rows["reward_low_risk"].notna().all()
    table = markdown(rows, ["k10", "k5"])
    assert table.splitlines()[2].startswith("| k10 | irl_risk | 2 |")
    r = CliRunner().invoke(app, [str(a) for a in ["ablate", "--variants", variants, "--out", out, "--table",
                                                   "--params", params]])
    assert r.exit_code == 0 and "| k5 | irl_risk | 2 |" in r.output


def test_the_budget_figure(tmp_path):
    from pipeline.tools.ablate import budget_figure
    from socialnav.errors import InputError

    rows = pd.DataFrame([{"variant": v, "method": m, "seed": s, "dataset": "students001", "success": 0.1 * i + 0.01 * s,
                          "train_s": 60.0 * 3 ** i} for i, v in enumerate(["b1", "b3", "b10"])
                         for m in ("irl_risk", "rl_risk") for s in range(3)])
    budget_figure(rows, ["b1", "b3", "b10"], "students001", tmp_path / "b.png")
    assert (tmp_path / "b.png").read_bytes().startswith(b"\x89PNG")
    with pytest.raises(InputError, match="no rows"):
        budget_figure(rows, ["b1"], "zara", tmp_path / "z.png")
    assert not (tmp_path / "z.png").exists()


def _table(tmp_path, rows: list[dict]):
    from pipeline.tools.ablate import HEADER

    out = tmp_path / "a.tsv"
    out.write_text(HEADER + "\n" + "".join(row_line(r) for r in rows))
    return out


def _row(variant: str, seed: int, success: float) -> dict:
    return {**{c: 0.0 for c in COLUMNS}, "variant": variant, "method": "irl_risk", "seed": seed,
            "dataset": "students001", "success": success, "best_iteration": 3}


def test_the_table_is_read_back_exactly_and_every_row_is_checked(tmp_path):
    out = _table(tmp_path, [_row("base", 0, 0.5), _row("k5", 1, 0.625)])
    rows = read_table(out)
    assert list(rows.columns) == list(COLUMNS) and rows["success"].tolist() == [0.5, 0.625]
    text = out.read_text()
    out.write_text(text.replace("0.625", "0.999"))                    # a hand edit of one figure
    with pytest.raises(InputError, match=r"a.tsv:3: row does not match its row_sha256 \(damaged or edited\)"):
        read_table(out)
    out.write_text(text.replace("k5\t", "a\tb\nc\t", 1))             # the probe's made-up rows
    with pytest.raises(InputError, match=r"a.tsv:3: row does not match"):
        read_table(out)
    out.write_text(text[:-5])
    with pytest.raises(InputError, match="cut short"):
        read_table(out)
    out.write_text("\t".join(COLUMNS) + "\n")
    with pytest.raises(InputError, match="written before rows carried a digest"):
        read_table(out)
    r = CliRunner().invoke(app, ["ablate", "--out", str(out), "--table"])
    assert r.exit_code == 2 and r.output.startswith(f"error: {out}:1: expected the header"), r.output


@pytest.mark.parametrize("name", ["a\tb\nc", "x y", "../v", ""])
def test_a_variant_name_follows_the_name_rule(tmp_path, name):
    variants = tmp_path / "v.yaml"
    variants.write_text(yaml.safe_dump({name: ["env.control_every=5"]}))
    r = CliRunner().invoke(app, ["ablate", "--variants", str(variants), "--out", str(tmp_path / "a.tsv")])
    assert r.exit_code == 2 and "variant name" in r.output and "expected 1-64 letters" in r.output, r.output
    assert not (tmp_path / "a.tsv").exists()


def test_the_markdown_table_shows_the_learned_rewards_contrast_per_seed():
    # Each seed's contrast is its mean over the datasets of high − low; the cell is their mean ± sd.
    rows = pd.DataFrame([{"variant": "v", "method": m, "seed": s, "dataset": d, "success": 0.5, "collided": 0.1,
                          "orientation_change_deg": 1.0, "train_s": 10.0,
                          "reward_high_risk": (float("nan") if m == "rl_risk" else hi),
                          "reward_low_risk": (float("nan") if m == "rl_risk" else lo)}
                         for m in ("irl_risk", "rl_risk")
                         for s, d, hi, lo in [(0, "a", -0.1, 0.1), (0, "b", -0.3, 0.1),    # seed 0: -0.2, -0.4
                                              (1, "a", 0.0, 0.0), (1, "b", 0.2, 0.0)]])   # seed 1: 0.0, +0.2
    lines = markdown(rows).splitlines()
    assert "reward high − low risk" in lines[0]
    irl = lines[2].split(" | ")
    assert irl[-2] == f"-0.1000 ± {np.std([-0.3, 0.1], ddof=1):.4f}"      # seeds -0.3 and +0.1
    assert lines[3].split(" | ")[-2] == "—"                             # the hand-made reward learns nothing
