"""The CPU float path (socialnav.floatpath): pinned before numpy and torch load, checked where it matters."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys

import pytest

from socialnav import floatpath
from socialnav.config import Params, run_fingerprint

x86_avx2 = pytest.mark.skipif(not floatpath.applies(), reason="the portable path names x86 levels")


def _python(code: str, **env: str) -> subprocess.CompletedProcess:
    base = {k: v for k, v in os.environ.items() if k not in (floatpath.SWITCH, *floatpath.PORTABLE)}
    return subprocess.run([sys.executable, "-c", code], env={**base, **env}, capture_output=True, text=True,
                          timeout=120)


REPORT = "import json; from socialnav import floatpath; print(json.dumps(floatpath.check()))"


@x86_avx2
def test_import_socialnav_pins_the_portable_path_over_the_shells_settings():
    # The shell asks for torch's scalar kernels and MKL's compatible branch: the portable path wins.
    proc = _python("import socialnav, numpy, torch; " + REPORT, ATEN_CPU_CAPABILITY="default", MKL_CBWR="COMPATIBLE")
    assert proc.returncode == 0, proc.stderr
    found = json.loads(proc.stdout)
    assert found["mode"] == "portable" and found["mkl_cbwr"] == "AVX2" and found["numpy"] != "X86_V4"
    assert found["aten"] in ("AVX2", "DEFAULT")               # DEFAULT only on a CPU without AVX2 (with a warning)


@x86_avx2
def test_numpy_imported_first_is_an_error_that_says_so():
    proc = _python("import numpy, socialnav; " + REPORT)
    if json.loads(_python("import socialnav, numpy; " + REPORT).stdout)["numpy"] == "baseline":
        pytest.skip("this CPU has no AVX2: numpy has no wider loops to refuse")
    if proc.returncode == 0 and json.loads(proc.stdout)["numpy"] != "X86_V4":
        pytest.skip("this CPU has no AVX-512: numpy's loops are the portable ones whatever the order")
    assert proc.returncode != 0
    assert "FloatPathError: the portable float path is not in force" in proc.stderr
    assert "numpy or torch was imported before socialnav" in proc.stderr


def test_native_leaves_the_libraries_alone_and_a_bad_switch_is_named():
    proc = _python("import os, socialnav; print(os.environ.get('MKL_CBWR', '-'))", SOCIALNAV_FLOAT_PATH="native")
    assert proc.returncode == 0 and proc.stdout.strip() == "-"
    proc = _python("import socialnav; " + REPORT, SOCIALNAV_FLOAT_PATH="fast")     # the import itself does not fail
    assert proc.returncode != 0
    assert "SOCIALNAV_FLOAT_PATH='fast': expected one of ['portable', 'native']" in proc.stderr


def test_a_native_run_has_another_fingerprint(monkeypatch):
    params = Params()
    monkeypatch.delenv(floatpath.SWITCH, raising=False)
    portable = run_fingerprint(params, "irl_risk", 0)
    monkeypatch.setenv(floatpath.SWITCH, "portable")
    assert run_fingerprint(params, "irl_risk", 0) == portable    # unset means portable: the same runs
    monkeypatch.setenv(floatpath.SWITCH, "native")
    assert run_fingerprint(params, "irl_risk", 0) != portable    # never resumed across float paths


def test_cpu_class_names_the_vendor_and_the_widest_vector_unit():
    intel = "processor\t: 0\nvendor_id\t: GenuineIntel\nflags\t\t: fpu sse2 avx avx2 fma avx512f avx512bw\n\n" \
            "processor\t: 1\nvendor_id\t: GenuineIntel\nflags\t\t: fpu sse2 avx avx2 fma avx512f avx512bw\n"
    assert floatpath.cpu_class(intel) == "GenuineIntel/avx512"
    assert floatpath.cpu_class("vendor_id : AuthenticAMD\nflags : fpu sse2 avx avx2 fma\n") == "AuthenticAMD/avx2"
    assert floatpath.cpu_class("vendor_id : GenuineIntel\nflags : fpu sse2 sse4_2\n") == "GenuineIntel/sse"
    assert floatpath.cpu_class("") == f"{platform.machine().lower()}/sse"     # no vendor line: the architecture
