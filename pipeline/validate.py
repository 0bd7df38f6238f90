"""Stage `validate`: the whole params.yaml must validate before any other stage runs.

DVC runs a stage only when something it depends on changed, and each stage reads only its
own sections, so a misspelt top-level section (``trian:``) or a bad value no stage reads would
otherwise pass ``dvc repro`` unnoticed. This stage depends on every key of the file; the first
real stage (`fetch`) depends on its output, so every stage waits for it. The output's bytes do
not depend on the parameters: when the file validates, DVC sees the same output as before and
reruns nothing downstream because of this stage.
"""

from __future__ import annotations

from pathlib import Path

from socialnav.config import Params
from socialnav.io import write_atomic

# Every stage depends on this marker: its bytes stay as first written (the schema was then one file,
# socialnav/config.py): a stage rerun after the move writes the bytes it wrote before.
OK = "params.yaml validated by `socialnav validate` (socialnav/config.py)\n"


def run(params: Params, out: Path) -> None:
    """``params`` has validated (the CLI loads it): write the constant marker ``out`` atomically."""
    del params
    write_atomic(Path(out), lambda p: p.write_text(OK))
