"""Shared fixtures: the data mirror (real UCY files) and parsed real scenes."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from socialnav.config import Params

REPO = Path(__file__).resolve().parents[1]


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
