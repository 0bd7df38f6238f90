"""Shared fixtures: the data mirror (real UCY files) and parsed real scenes.

``socialnav`` is imported before numpy and torch: it pins the portable CPU float path
(``socialnav.floatpath``), so the tests' bytes and tolerances are those of every x86-64 machine with AVX2.
"""

from __future__ import annotations

import socialnav  # noqa: F401  (first: pins the float path before numpy and torch are imported)

import os
from pathlib import Path

import numpy as np
import pytest
import torch

from socialnav import floatpath
from socialnav.config import Params

FLOAT_PATH = floatpath.check()   # fails the run at once if numpy or torch was imported before socialnav
# `dvc init` in a test's temporary repository starts DVC's analytics daemon before `core.analytics false` can be
# set there; the variable stops it, so no test process reaches for the network.
os.environ["DVC_NO_ANALYTICS"] = "1"

REPO = Path(__file__).resolve().parents[1]

# The longest test files (minutes each: whole tiny DAGs, known-answer training runs), collected first so that
# `pytest -n 2 --dist loadfile --no-loadscope-reorder` (the Makefile's) hands them out before the short ones and no
# worker is left with one at the end. Without the flag pytest-xdist reorders the files by their number of tests,
# which sends the one-test end-to-end file last (docs/performance.md: 850 s of pytest instead of 634 s).
LONGEST_FIRST = ("pipeline/test_dvc_e2e.py", "pipeline/test_repro.py", "pipeline/test_benchmark_e2e.py",
                 "il/test_il_known_answer.py",
                 "irl/test_known_answer_avoidance.py", "irl/test_known_answer.py", "pipeline/test_ablate.py")


def pytest_collection_modifyitems(config, items):
    def rank(item) -> int:
        path = Path(str(item.fspath)).resolve().relative_to(REPO / "tests").as_posix()
        return LONGEST_FIRST.index(path) if path in LONGEST_FIRST else len(LONGEST_FIRST)

    items.sort(key=rank)     # stable: the order within a file, and among the other files, is kept


def mirror_dir() -> Path | None:
    env = os.environ.get("SOCIALNAV_DATA_MIRROR")
    candidates = [Path(env)] if env else []
    candidates.append(REPO.parent / "shared" / "data" / "ucy")
    for c in candidates:
        if (c / "students003.vsp").exists():
            return c
    return None


@pytest.fixture(scope="session")
def mirror() -> Path:
    m = mirror_dir()
    if m is None:
        pytest.skip("UCY data mirror not found (set SOCIALNAV_DATA_MIRROR)")
    return m


@pytest.fixture(scope="session")
def params() -> Params:
    """The defaults on the fixed decision schedule (``env.decide_on: interval``): the known answers count
    decisions every ``env.control_every`` frames. The event rule (the default) has tests of its own."""
    return Params.model_validate({"env": {"decide_on": "interval"}})


@pytest.fixture(scope="session")
def real_scene_factory(mirror, params):
    """Parse a real scene from the mirror once per session."""
    from socialnav.data.vsp import load_vsp_scene

    cache: dict = {}

    def get(name: str):
        if name not in cache:
            cache[name] = load_vsp_scene(mirror / f"{name}.vsp", name, params.data).scene
        return cache[name]

    return get


@pytest.fixture(autouse=True, scope="session")
def one_torch_thread():
    """Like the train stage (train.num_threads: 1): 2 threads collapse when another process holds a core."""
    torch.set_num_threads(1)


@pytest.fixture(scope="session")
def tiny(real_scene_factory, params):
    """A tiny real training setup: students003, its first 8 pedestrians, risk features (``tests.support.Setup``)."""
    from socialnav.env.replay import EnvParams
    from socialnav.features.core import make_feature_set
    from tests.support import Setup, expert_of

    scene = real_scene_factory("students003")
    env = EnvParams.from_config(params.env, scene.fps)
    features = make_feature_set("risk", params.features, env)
    return Setup(scene, env, features, expert_of(scene, env, features, np.arange(8)))
