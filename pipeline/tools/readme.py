"""Command `readme`: README's results table is the report's ``reports/summary.md`` (not a DVC stage).

``make repro`` runs it after the pipeline, so README shows the numbers of the run that produced the
report, and its picture (:data:`FIGURE`, the report's outcomes figure of the table's first dataset);
``--check`` only compares (exit 1 when they differ), for a test or a CI step after ``make repro``.
Every results block is replaced (and checked), and a summary that holds a marker itself is refused.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from socialnav.errors import InputError
from socialnav.io import atomic_path, read_text
from socialnav.report.benchmark import BEGIN as BENCH_BEGIN
from socialnav.report.benchmark import END as BENCH_END
from socialnav.report.summary import BEGIN, END, replace_block


def replace_blocks(text: str, table: str, readme: Path, summary: Path, markers: tuple[str, str] = (BEGIN, END)) -> str:
    """``text`` with *every* results block (``BEGIN`` ... ``END``) replaced by ``table``; InputError when the
    table itself holds a marker (its copies would pile up in README across runs), when README has no block,
    or a marker without its partner, or one block inside another."""
    begin, end_marker = markers   # the block's markers (the results table's by default)
    for marker in (begin, end_marker):
        if marker in table:
            raise InputError(f"{summary}: holds the marker {marker}; expected only the results table (rerun "
                             "`socialnav report`)")
    if begin not in text:
        return replace_block(text, table, readme, begin, end_marker)          # its own error: no markers
    out, rest = [], text
    while begin in rest or end_marker in rest:
        start, end = rest.find(begin), rest.find(end_marker)
        if start < 0 or end < start:
            raise InputError(f"{readme}: a marker {end_marker} without its {begin} before it; expected pairs of "
                             "markers")
        block_end = end + len(end_marker)
        if rest.find(begin, start + len(begin), end) >= 0:
            raise InputError(f"{readme}: a results block inside another (two {begin} before one {end_marker})")
        out.append(replace_block(rest[:block_end], table, readme, begin, end_marker))
        rest = rest[block_end:]
    return "".join(out) + rest


FIGURE = Path("docs/outcomes.png")   # README's picture, relative to README's folder


def figure_of(table: str, summary: Path) -> Path | None:
    """The report's outcomes figure of the first dataset in the results table's header (``| method | <dataset>
    success | ...``): ``<summary's folder>/figures/outcomes_<dataset>.png``, None when there is none."""
    header = table.splitlines()[0] if table.strip() else ""
    cells = [c.strip() for c in header.strip().strip("|").split("|")]
    if len(cells) < 2 or not cells[1].endswith(" success"):
        return None
    path = Path(summary).parent / "figures" / f"outcomes_{cells[1].removesuffix(' success')}.png"
    return path if path.is_file() else None


def run(summary: Path, readme: Path, check: bool = False, benchmark: bool = False) -> int:
    """Replace every results block of README by ``summary`` (or, with ``check``, return 1 if any differs);
    ``benchmark``: the benchmark's block (``reports/benchmark_summary.md``, ``make benchmark``) instead."""
    summary, readme = Path(summary), Path(readme)
    table = read_text(summary, "the results table",
                      missing="not found (run the pipeline first: `make benchmark` or `socialnav benchmark-report`)"
                      if benchmark else "not found (run the pipeline first: `make repro` or `socialnav report`)")
    text = read_text(readme, "a README")
    new = replace_blocks(text, table, readme, summary, (BENCH_BEGIN, BENCH_END) if benchmark else (BEGIN, END))
    # The main run's block comes with its picture: the report's outcomes figure of the table's first dataset.
    source = None if benchmark else figure_of(table, summary)
    target = readme.parent / FIGURE
    if check:
        same = new == text and (source is None or (target.is_file() and target.read_bytes() == source.read_bytes()))
        print(f"{readme}: results {'agree with' if same else 'differ from'} {summary}")
        return 0 if same else 1
    if source is not None:
        target.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(target) as tmp:
            shutil.copyfile(source, tmp)
    if new != text:
        with atomic_path(readme) as tmp:
            tmp.write_text(new, encoding="utf-8")
    print(f"{readme}: results {'updated from' if new != text else 'already equal to'} {summary}")
    return 0
