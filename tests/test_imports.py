"""Package imports stay light: a package's ``__init__`` imports none of its submodules, and nothing below
the learned policies pulls in torch (nor anything outside viz rerun)."""

from __future__ import annotations

import subprocess
import sys

import pytest

LIGHT = ["socialnav.env.replay", "socialnav.features.core", "socialnav.data.scene", "socialnav.eval.trace",
         "socialnav.eval.metrics", "socialnav.eval.rollout", "socialnav.control.registry", "socialnav.demos.svf",
         "socialnav.viz"]
PACKAGES = ["socialnav.env", "socialnav.features", "socialnav.data", "socialnav.eval", "socialnav.control",
            "socialnav.viz"]


def _python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("module", LIGHT)
def test_import_pulls_in_neither_torch_nor_rerun(module):
    res = _python(f"import {module}, sys; heavy = {{'torch', 'rerun'}} & set(sys.modules); assert not heavy, heavy")
    assert res.returncode == 0, res.stderr


def test_package_inits_import_no_submodule():
    res = _python(f"import sys, {', '.join(PACKAGES)}; "
                  f"subs = [m for m in sys.modules if m.startswith({tuple(p + '.' for p in PACKAGES)})]; "
                  "assert not subs, subs")
    assert res.returncode == 0, res.stderr
