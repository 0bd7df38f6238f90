"""The float path: which CPU kernels compute the project's floats, pinned so results do not depend on the CPU.

Training is deterministic on one machine, but the bytes it writes depend on the kernels the libraries pick
for the processor they run on: torch's ATen vector level (AVX-512 or AVX2), MKL's code path (which MKL also
picks by vendor) and numpy's own dispatched loops (numpy's ``X86_V4`` group, AVX-512, sums and
transcendentals in other orders and approximations than its ``X86_V3`` loops). On two AVX-512 machines, one
Intel, one AMD, the same run gave other digests natively. The **portable** path (the default)
pins every one of them to a level that every x86-64 machine with AVX2 can run:

==========================  ===============================  ==============================================
variable                    portable value                   what it pins
==========================  ===============================  ==============================================
``ATEN_CPU_CAPABILITY``     ``avx2``                         torch's vectorised kernels (same code on every
                                                             AVX2 CPU, whatever the vendor)
``MKL_CBWR``                ``AVX2``                         MKL's conditional-numerical-reproducibility
                                                             branch: its AVX2 code path (chosen by vendor:
                                                             the bytes are per processor class anyway;
                                                             ``COMPATIBLE`` was 3x slower)
``NPY_DISABLE_CPU_FEATURES``  ``X86_V4 AVX512_ICL AVX512_SPR``  numpy's AVX-512 loops, so numpy runs its
                                                             AVX2 (``X86_V3``) ones
``ONEDNN_MAX_CPU_ISA``      ``AVX2``                         oneDNN's JIT kernels, if torch uses them
==========================  ===============================  ==============================================

The thread count is the other half: ``train.num_threads`` (part of each run's fingerprint) is set by every
stage that trains or evaluates, and the tests use one thread.

The switch is the environment variable ``SOCIALNAV_FLOAT_PATH``: ``portable`` (default) or ``native``, the
libraries' own choice for this CPU (faster: docs/performance.md; results then hold on this CPU only, and a
run's fingerprint says so, so a portable run is never resumed natively or the other way round). The values
must be set before numpy or torch is first imported, which is why ``import socialnav`` (every module of the
project, the ``socialnav`` command, the tests' conftest) calls :func:`pin` first; :func:`check` says so
clearly when something imported them earlier. On other processors (ARM, x86 without AVX2) and on a GPU the
results are deterministic but not the same bytes: docs/performance.md.

What it does not give: the same bytes on every x86-64 machine. An AMD EPYC without AVX-512 ran the
regression digests' three tiny runs deterministically but to other bytes than an Intel Xeon (AVX-512),
and no setting of MKL's branch, OpenBLAS's core type or numpy's loops there
gave the Xeon's. Results hold per :func:`cpu_class`; tests/irl/test_regression_digest.py pins one digest per
class measured.
"""

from __future__ import annotations

import os
import platform
import sys
from pathlib import Path

from socialnav.errors import InputError

SWITCH = "SOCIALNAV_FLOAT_PATH"
MODES = ("portable", "native")
PORTABLE = {
    "ATEN_CPU_CAPABILITY": "avx2",
    "MKL_CBWR": "AVX2",
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
    "ONEDNN_MAX_CPU_ISA": "AVX2",
}
_X86 = ("x86_64", "amd64", "i386", "i686")


class FloatPathError(InputError):
    """The float path asked for is not the one in force (a library was imported first), or the switch is bad.
    An input error: the CLI prints it on one line and exits 2."""


def mode() -> str:
    """``portable`` or ``native``, from :data:`SWITCH` (unset or empty: portable)."""
    value = os.environ.get(SWITCH, "").strip().lower() or "portable"
    if value not in MODES:
        raise FloatPathError(f"environment variable {SWITCH}={os.environ[SWITCH]!r}: expected one of {list(MODES)}")
    return value


def applies() -> bool:
    """Whether the portable settings mean anything here: an x86-64 processor (they name x86 levels)."""
    return platform.machine().lower() in _X86


def cpu_class(cpuinfo: str | None = None) -> str:
    """The processor as far as its float bytes are known to depend on it: ``<vendor>/<widest vector unit>``, e.g.
    ``GenuineIntel/avx512`` or ``AuthenticAMD/avx2``, from ``/proc/cpuinfo`` (or the text given); the machine's
    architecture where that file is missing. The portable path gives one machine's bytes on every run, but not the
    same bytes on every class (docs/performance.md, "The float path")."""
    if cpuinfo is None:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            return platform.machine().lower() or "unknown"
    fields: dict[str, str] = {}
    for line in cpuinfo.splitlines():
        key, _, value = line.partition(":")
        fields.setdefault(key.strip(), value.strip())
    flags = set(fields.get("flags", "").split())
    width = "avx512" if "avx512f" in flags else "avx2" if "avx2" in flags else "sse"
    return f"{fields.get('vendor_id') or platform.machine().lower() or 'unknown'}/{width}"


def pin() -> None:
    """Set the portable values in this process's environment (inherited by every child it starts), overriding
    the shell's, unless :data:`SWITCH` is ``native``. Effective only before numpy and torch are imported.
    A bad :data:`SWITCH` value changes nothing here (an import does not fail): :func:`check` names it."""
    if os.environ.get(SWITCH, "").strip().lower() in ("", "portable") and applies():
        os.environ.update(PORTABLE)


def in_force(torch: bool = True) -> dict[str, str]:
    """What the imported libraries actually run: torch's ATen level, numpy's widest dispatched group, MKL's
    branch as set. Imports numpy and torch (call it after :func:`pin`); ``torch=False`` leaves torch out (a
    process that runs numpy only, e.g. a baseline's evaluation, need not pay its import): its fields say
    ``not imported``."""
    import numpy as np

    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:   # numpy < 2
        # the same name from numpy 1's module path: a fallback import, not a second definition
        from numpy.core._multiarray_umath import __cpu_features__ as features  # type: ignore[no-redef]
    numpy_level = "X86_V4" if features.get("X86_V4") or features.get("AVX512_SKX") else (
        "X86_V3" if features.get("X86_V3") or features.get("AVX2") else "baseline")
    aten = version = "not imported"
    if torch:
        import torch as th

        aten, version = th.backends.cpu.get_cpu_capability(), th.__version__
    return {"mode": mode(), "machine": platform.machine(), "aten": aten, "numpy": numpy_level,
            "mkl_cbwr": os.environ.get("MKL_CBWR", ""), "numpy_version": np.__version__, "torch_version": version}


def check(torch: bool = True) -> dict[str, str]:
    """:func:`in_force`, after making sure the portable path is what runs when it is asked for (``torch=False``:
    numpy's only, and torch is not imported).

    Raises :class:`FloatPathError` when numpy or torch run wider kernels than the portable path allows (they
    were imported before ``socialnav``, so :func:`pin` came too late). A processor without AVX2 cannot run
    the portable path at all: that is said once on stderr, and the run goes on (deterministic on this CPU)."""
    found = in_force(torch)
    if found["mode"] != "portable" or not applies():
        return found
    if (torch and found["aten"] not in ("AVX2", "DEFAULT")) or found["numpy"] == "X86_V4":
        raise FloatPathError(
            f"the portable float path is not in force (torch kernels {found['aten']}, numpy {found['numpy']}; "
            f"expected AVX2 and X86_V3): numpy or torch was imported before socialnav. Import socialnav first, "
            f"or set {' '.join(f'{k}={v!r}' for k, v in PORTABLE.items())} in the environment, or "
            f"{SWITCH}=native for this CPU's own kernels")
    if found["aten"] == "DEFAULT" or found["numpy"] == "baseline":
        sys.stderr.write(f"warning: this CPU has no AVX2 (torch kernels {found['aten']}, numpy {found['numpy']}): "
                         "results are deterministic here but not the portable path's bytes\n")
    return found
