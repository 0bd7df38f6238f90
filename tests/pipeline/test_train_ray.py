"""`socialnav repro` on a real 2-node Ray cluster (runner.executor ray), checkpoints equal to a sequential run.

Ray binds to the machine's interface unless it runs in a network namespace that has only the
loopback interface, so this test runs only there: ``make test-ray`` installs the ray extra and
runs it under ``unshare -n`` (it skips anywhere else, e.g. in ``make test``).
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
import yaml

from tests.pipeline.test_dvc_e2e import BIN, _run, _tiny_params, tiny_repo  # noqa: F401 - fixture
from tests.pipeline.test_repro import TRAIN, _same_run

ray = pytest.importorskip("ray", reason="the ray extra is not installed (make test-ray)")
PORT = 6391


def _only_loopback() -> bool:
    """This process's network namespace has no interface but ``lo`` (/proc/net/dev is per namespace)."""
    lines = Path("/proc/net/dev").read_text().splitlines()[2:]
    return [ln.split(":")[0].strip() for ln in lines] == ["lo"]


@pytest.fixture(scope="module")
def cluster():
    if not _only_loopback():
        pytest.skip("Ray must run in a network namespace with only 'lo' here: run `make test-ray`")
    env = {**os.environ, "RAY_AUTH_MODE": "disabled", "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}"}
    ray_bin = str(BIN / "ray")
    subprocess.run([ray_bin, "start", "--head", "--port", str(PORT), "--num-cpus", "1", "--include-dashboard",
                    "false", "--disable-usage-stats"], env=env, check=True, capture_output=True, timeout=120)
    try:
        subprocess.run([ray_bin, "start", "--address", f"127.0.0.1:{PORT}", "--num-cpus", "1",
                        "--disable-usage-stats"], env=env, check=True, capture_output=True, timeout=120)
        yield f"127.0.0.1:{PORT}"
    finally:
        subprocess.run([ray_bin, "stop", "--force"], env=env, capture_output=True, timeout=120)


@pytest.mark.slow
def test_the_matrix_on_a_two_node_cluster_equals_a_sequential_run(cluster, tiny_repo):  # noqa: F811
    root = tiny_repo
    os.environ["RAY_AUTH_MODE"] = "disabled"
    ray.init(address=cluster)
    try:
        nodes = [n for n in ray.nodes() if n["Alive"]]
        assert len(nodes) == 2 and all(n["NodeManagerAddress"] == "127.0.0.1" for n in nodes), nodes
    finally:
        ray.shutdown()
    raw = _tiny_params()
    raw["train"].update(TRAIN)
    raw["runner"].update({"executor": "ray", "ray_address": cluster})
    (root / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    out = _run(["socialnav", "repro", "train"], root)
    assert "a Ray cluster" in out and sum(f"train@{m}-{s}: done in" in out for m in TRAIN["methods"]
                                          for s in TRAIN["seeds"]) == 4, out
    assert "0 of" in _run(["socialnav", "repro", "train"], root)
    for method, seed in (("irl_risk", 1), ("rl_risk", 0)):
        seq = root / f"sequential_{method}_{seed}"
        _run(["socialnav", "train", "--method", method, "--seed", str(seed), "--scenes", "data/scenes",
              "--features", "data/features", "--out", str(seq)], root)
        _same_run(root / f"data/models/{method}/seeds/seed_{seed}", seq)
    lock = yaml.safe_load((root / "dvc.lock").read_text())["stages"]
    assert {f"train@{m}-{s}" for m in TRAIN["methods"] for s in TRAIN["seeds"]} <= set(lock)
    assert (root / ".socialnav-repro" / "train_irl_risk-0.log").is_file()     # each worker's output kept
