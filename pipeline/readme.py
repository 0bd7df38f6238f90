"""Command `readme`: README's results table is the report's ``reports/summary.md`` (not a DVC stage).

``make repro`` runs it after the pipeline, so README shows the numbers of the run that produced the
report; ``--check`` only compares (exit 1 when they differ), for a test or a CI step after ``make repro``.
"""

from __future__ import annotations

from pathlib import Path

from socialnav.errors import InputError
from socialnav.io import atomic_path
from socialnav.report.summary import replace_block


def run(summary: Path, readme: Path, check: bool = False) -> int:
    """Replace README's results block by ``summary`` (or, with ``check``, return 1 if they differ)."""
    summary, readme = Path(summary), Path(readme)
    try:
        table = summary.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{summary}: not found (run the pipeline first: `make repro` or `socialnav report`)") from None
    try:
        text = readme.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{readme}: not found") from None
    new = replace_block(text, table, readme)
    if check:
        same = new == text
        print(f"{readme}: results {'agree with' if same else 'differ from'} {summary}")
        return 0 if same else 1
    if new != text:
        with atomic_path(readme) as tmp:
            tmp.write_text(new, encoding="utf-8")
    print(f"{readme}: results {'updated from' if new != text else 'already equal to'} {summary}")
    return 0
