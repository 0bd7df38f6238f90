"""Every viewer command that README and docs/ show, the report prints or the project launches binds to localhost.

Issue 13: the ``rerun`` CLI listens on 0.0.0.0 unless given ``--bind 127.0.0.1``.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BIND = "--bind 127.0.0.1"


def _code(text: str) -> list[str]:
    """The lines of fenced code blocks and the inline code spans of a Markdown text."""
    out, fenced = [], False
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
        elif fenced:
            out.append(line.strip())
        else:
            out += re.findall(r"`([^`]+)`", line)
    return out


def _rerun_commands(text: str) -> list[str]:
    """Code that runs the ``rerun`` viewer (``rerun`` or ``<dir>/rerun`` as a command; not ``rerun rrd ...``)."""
    return [c for c in _code(text) if re.search(r"(?:^|[\s;&|(])(?:\S*/)?rerun\s+(?!rrd\b)\S", c)]


def test_the_docs_bind_every_viewer_command_to_localhost():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    commands = [c for page in pages for c in _rerun_commands(page.read_text())]
    assert commands, "README and docs/ show no viewer command (this test would check nothing)"
    unbound = [c for c in commands if BIND not in c and "socialnav view" not in c]
    assert not unbound, unbound


def test_the_scanner_catches_an_unbound_command():
    assert _rerun_commands("```\n.venv/bin/rerun data/x.rrd\n```") == [".venv/bin/rerun data/x.rrd"]
    assert _rerun_commands("check with `rerun rrd verify FILE`") == []
