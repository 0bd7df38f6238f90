"""Methods from a package outside the repository (entry point group ``socialnav.methods``, socialnav/methods.py).

A throwaway package in a temporary folder, found through its ``.dist-info`` on PYTHONPATH as an installed one
would be, registers a learned method on the MEDIRL trainer, a baseline with its own controller class and a comparison
for the report. No file of socialnav names either. Checked:

- validate accepts them in train.methods and eval.baselines, and ``socialnav train --help`` lists the learned one;
- a plugin that fails to import, returns something that is no MethodSpec, takes a built-in's name, names a
  trainer section params.yaml does not have, or compares an unknown method stops validate with one line naming
  the plugin;
- end to end (slow): `socialnav repro` on a tiny params file trains, selects, evaluates and reports both, and the
  benchmark runs them in its fold.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from socialnav.config import Params, ucy_registry

REPO = Path(__file__).resolve().parents[1]

PLUGIN = '''
from socialnav.methods import TRAINERS, Comparison, MethodSpec


def methods():
    return [MethodSpec("irl_mine", True, feature_set="risk", trainer=TRAINERS["medirl"], colour=(11, 22, 33, 255),
                       group="learned reward"),
            MethodSpec("half_speed", False, controller="half_speed", factory="snplug.control:HalfSpeed",
                       colour=(44, 55, 66, 255), params_section="half_speed",
                       params_model="snplug.params:HalfSpeedConfig"),
            Comparison("my reward against walking at half speed", ("irl_mine", "half_speed"))]
'''
CONTROL = '''
from socialnav.control.baselines import StraightToGoal


class HalfSpeed(StraightToGoal):
    """Straight to the goal at a fraction (baselines.half_speed.factor) of the replaced pedestrian's mean speed."""

    name = "half_speed"

    def __init__(self, env, cfg):
        super().__init__(env)
        self.factor = cfg.factor

    def reset(self, scene, state):
        super().reset(scene, state)
        self._speed = self.factor * self._speed
'''
MODEL = '''
from pydantic import Field

from socialnav.config import Section


class HalfSpeedConfig(Section):
    factor: float = Field(0.5, gt=0, le=1, description="the fraction of the pedestrian's speed kept")
'''


def write_plugin(root: Path, body: str = PLUGIN, entry: str = "snplug:methods") -> Path:
    """Package ``snplug`` and its dist-info under ``root`` (what `pip install` would leave in site-packages)."""
    (root / "snplug").mkdir(parents=True, exist_ok=True)
    (root / "snplug" / "__init__.py").write_text(body)
    (root / "snplug" / "control.py").write_text(CONTROL)
    (root / "snplug" / "params.py").write_text(MODEL)
    info = root / "snplug-0.1.dist-info"
    info.mkdir(exist_ok=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: snplug\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[socialnav.methods]\nmine = {entry}\n")
    return root


def _socialnav(args: list, plugin: Path, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": f"{plugin}{os.pathsep}{REPO}", "NO_COLOR": "1"}
    code = "import sys; from pipeline.cli import app; sys.argv[0] = 'socialnav'; app()"
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=120)


def test_a_plugin_s_methods_validate_and_are_listed(tmp_path):
    plugin = write_plugin(tmp_path / "plug")
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({"train": {"methods": ["irl_risk", "irl_mine"]},
                                                          "eval": {"baselines": ["half_speed", "orca"]},
                                                          "baselines": {"half_speed": {"factor": 0.25}}}))
    r = _socialnav(["validate"], plugin, tmp_path)
    assert r.returncode == 0, r.stderr
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump({"baselines": {"half_speed": {"factr": 0.25}}}))
    r = _socialnav(["validate", "--params", "bad.yaml"], plugin, tmp_path)
    assert r.returncode == 2 and "baselines.half_speed.factr" in r.stderr, r.stderr
    r = _socialnav(["train", "--help"], plugin, tmp_path)
    assert "irl_mine" in r.stdout
    r = _socialnav(["validate"], tmp_path / "nowhere", tmp_path)       # without the plugin: an unknown name
    assert r.returncode == 2 and "unknown learned method 'irl_mine'" in r.stderr, r.stderr


@pytest.mark.parametrize(("body", "entry", "expected"), [
    ("import no_such_module\n", "snplug:methods", "cannot be loaded: ModuleNotFoundError: No module named"),
    ("def methods():\n    return [1]\n", "snplug:methods", "returned int, expected socialnav.methods.MethodSpec"),
    (PLUGIN.replace('"half_speed", False, controller="half_speed"', '"orca", False, controller="orca"'),
     "snplug:methods", "method 'orca' is already registered (built in)"),
    (PLUGIN.replace('trainer=TRAINERS["medirl"]',
                    'trainer=TrainerSpec("mine", "snplug:X", "nope", "iterations", False)').replace(
        "import TRAINERS, Comparison, MethodSpec", "import TRAINERS, Comparison, MethodSpec, TrainerSpec"),
     "snplug:methods", "its trainer reads params section 'nope', which params.yaml does not have"),
    (PLUGIN, "snplug:absent", "cannot be loaded: AttributeError"),
    (PLUGIN.replace('("irl_mine", "half_speed")', '("irl_mine", "nobody")'), "snplug:methods",
     "comparison 'my reward against walking at half speed' names unknown method(s) ['nobody']"),
    (PLUGIN.replace("snplug.params:HalfSpeedConfig", "snplug.params:Nothing"), "snplug:methods",
     "baseline half_speed's params_model snplug.params:Nothing: cannot be loaded: AttributeError"),
], ids=["import", "not-a-spec", "clash", "section", "entry", "comparison", "params-model"])
def test_a_broken_plugin_stops_validate_with_one_line_naming_it(tmp_path, body, entry, expected):
    plugin = write_plugin(tmp_path / "plug", body, entry)
    (tmp_path / "params.yaml").write_text("{}\n")
    r = _socialnav(["validate"], plugin, tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and lines[0].startswith(f"error: plugin mine ({entry}, entry point group "
                                                   "socialnav.methods): "), r.stderr
    assert expected in lines[0], lines[0]


@pytest.mark.slow
def test_a_plugin_s_methods_run_end_to_end(tmp_path, mirror, monkeypatch):
    from tests.pipeline.test_dvc_e2e import _run, copy_repo

    plugin = write_plugin(tmp_path / "plug")
    monkeypatch.setenv("PYTHONPATH", f"{plugin}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    raw = Params().model_dump(mode="json", by_alias=True)
    tiny = {
        "data": {"scenes": {n: s.model_dump() for n, s in ucy_registry().items() if n in ("students003",
                                                                                         "students001")}},
        "features": {"sets": ["risk"], "scenes": ["students003"]},
        "irl": {"iterations": 2, "rl_updates_per_iter": 2, "reward_hidden": 16},
        "rl": {"n_steps": 4, "hidden": 16},
        "train": {"methods": ["irl_mine"], "seeds": [0], "max_peds": 6},
        "eval": {"datasets": {"students001": ["students001"]}, "baselines": ["half_speed", "ground_truth"],
                 "max_peds": 4, "bootstrap": 50, "drift_segments": [10], "compare_crowds": []},
        "record": {"episodes": "sample", "per_dataset": 1},
        "benchmark": {"folds": {"f1": {"test": ["students001"], "train": ["students003"]}}, "methods": ["irl_mine"],
                      "baselines": ["half_speed"], "seeds": [0], "reference": "irl_mine"},
    }
    for section, values in tiny.items():
        raw[section].update(values)
    root = copy_repo(tmp_path / "repo", raw, mirror)
    _run(["socialnav", "repro", "report", "bench_report", "--workers", "1"], root)
    summary = (root / "reports" / "summary.md").read_text()
    assert "`irl_mine`" in summary and "`half_speed`" in summary, summary
    report = (root / "reports" / "report.md").read_text()
    assert "- my reward against walking at half speed (`irl_mine` / `half_speed`): students001 " in report, report
    bench = (root / "reports" / "benchmark_summary.md").read_text()
    assert "irl_mine" in bench and "half_speed" in bench, bench
    assert list((root / "data" / "recordings" / "half_speed" / "students001").glob("*.rrd"))
