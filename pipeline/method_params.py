"""Stage `method_params`: per learned method, the params its runs read, one file each.

A train stage reads params sections env, features, rl, train and its trainer's own (irl, bc, gail or airl). DVC's
matrix cannot give each method its own params list, so every train stage would depend on every trainer's section
and a ``gail.*`` change would mark all of them stale. This stage depends on all of them and writes
``<out>/<method>.json`` (``socialnav.config.identity.method_params_record``: the values the method's run fingerprint
hashes, and its budget) for every method of ``train.methods``; each train stage depends on its method's file.
The file of a method whose values did not change keeps its bytes, so DVC reruns only the train stages whose
method's values changed (`socialnav train --method-params` checks the file is the params file's).
"""

from __future__ import annotations

import json
from pathlib import Path

from socialnav.config import Params
from socialnav.config.identity import method_params_record
from socialnav.io import atomic_dir


def record_text(params: Params, method: str) -> str:
    """The bytes of ``<method>.json``: sorted keys, so the same values give the same file."""
    return json.dumps(method_params_record(params, method), sort_keys=True, indent=1) + "\n"


def run(params: Params, out: Path) -> list[str]:
    """Write ``<out>/<method>.json`` for every ``train.methods`` method, replacing ``out`` atomically; returns the
    methods."""
    methods = list(params.train.methods)
    with atomic_dir(out) as tmp:
        for method in methods:
            (tmp / f"{method}.json").write_text(record_text(params, method))
    return methods
