"""Every reference in the documentation resolves, and nothing points outside the repository.

- every relative link and image in README.md and docs/*.md names an existing file, and its
  ``#anchor`` a heading of that file (GitHub's anchor rules);
- every repository path that README and docs/ mention (``socialnav/…``, ``tests/…``, ``docs/…``
  with a file extension) exists;
- every ``docs/…`` path in the code, its comments and docstrings (socialnav/, pipeline/, tests/,
  the yaml files, the Makefile) exists, and every "docs/<page>.md §N" names a section of that page;
- no file cites the specification or data notes that once lived outside the repository;
- no commit of this repository is named in README.md (outside its generated blocks) or a docs/ page other than
  the ledger, docs/runs.md: the ledger has which commit measured what (other hex ids, such as the upstream data's
  commits and checksums, are not this repository's and stay);
- every cell of the ledger's tables is at most 200 characters: the long details are its notes.
"""

from __future__ import annotations

import re
import subprocess
import unicodedata
from pathlib import Path

import pytest

from pipeline.tools import readme

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
CODE = [p for d in ("socialnav", "pipeline", "tests") for p in sorted((ROOT / d).rglob("*.py"))]
CODE += [ROOT / n for n in ("params.yaml", "ablations.yaml", "dvc.yaml", "Makefile", "pyproject.toml")]
# Documents that live outside a clone of this repository; nothing may cite them. Spelt in pieces so
# this file does not cite them either.
OUTSIDE = ["METHOD" + ".md", "DESIGN" + ".md", "STYLE" + ".md", "TOOLCHAIN" + ".md", "shared/" + "docs",
           "shared/data/" + "README"]
PARENT_SHARED = "../" + "shared"      # the folder beside the clone: only the CI wiring may use it

LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REPO_PATH = re.compile(r"(?<![\w./-])((?:socialnav|pipeline|tests|docs)/[\w./-]*\.(?:py|md|png|ya?ml|txt|toml))\b")
DOCS_PATH = re.compile(r"(?<![\w./-])(docs/[\w./-]*\w)")
SECTION = re.compile(r"(?<![\w./-])docs/([\w-]+\.md) §(\d+[a-z]?)(?:[–-](\d+[a-z]?))?")


def _prose(text: str) -> str:
    """A Markdown text without its fenced code blocks and inline code spans (links there are not links)."""
    out, fenced = [], False
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if not fenced:
            out.append(re.sub(r"`[^`]*`", "", line))
    return "\n".join(out)


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, markup and punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]|\[([^\]]*)\]\([^)]*\)", lambda m: m.group(1) or "", heading).strip().lower()
    kept = "".join(c for c in text if c in " -_" or unicodedata.category(c)[0] in "LN")
    return kept.replace(" ", "-")


def headings(page: Path) -> list[str]:
    """The headings of a Markdown file (not the ``#`` lines of its code blocks)."""
    out, fenced = [], False
    for line in page.read_text().splitlines() if page.exists() else []:
        if line.lstrip().startswith("```"):
            fenced = not fenced
        elif not fenced and (m := re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)):
            out.append(m.group(1))
    return out


def anchors(page: Path) -> set[str]:
    """Every heading anchor of a Markdown file (repeated headings get -1, -2, … as on GitHub)."""
    seen: dict[str, int] = {}
    out = set()
    for heading in headings(page):
        s = slug(heading)
        out.add(s if s not in seen else f"{s}-{seen[s]}")
        seen[s] = seen.get(s, 0) + 1
    return out


def broken_links(page: Path, root: Path = ROOT) -> list[str]:
    """``page: target`` for every relative link of ``page`` whose file or anchor does not exist."""
    bad = []
    for target in LINK.findall(_prose(page.read_text())):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):          # https:, mailto:, …
            continue
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists() or root.resolve() not in (dest, *dest.parents):
            bad.append(f"{page.name}: {target} (no such file in the repository)")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            bad.append(f"{page.name}: {target} (no heading #{anchor} in {dest.name})")
    return bad


def missing_paths(text: str, pattern: re.Pattern, root: Path = ROOT) -> list[str]:
    return sorted({p for p in pattern.findall(text) if not (root / p.rstrip("/.")).exists()})


def missing_sections(text: str, root: Path = ROOT) -> list[str]:
    """"docs/<page>.md §N" citations whose page has no heading numbered N."""
    bad = []
    for page, first, last in SECTION.findall(text):
        numbers = {m.group(1) for h in headings(root / "docs" / page) if (m := re.match(r"(\d+[a-z]?)\.\s", h))}
        bad += [f"docs/{page} §{n}" for n in (first, last) if n and n not in numbers]
    return bad


def _rel(p: Path) -> str:
    return str(p.relative_to(ROOT))


@pytest.mark.parametrize("page", PAGES, ids=_rel)
def test_every_relative_link_resolves(page):
    assert not broken_links(page)


@pytest.mark.parametrize("page", PAGES, ids=_rel)
def test_every_repository_path_the_docs_mention_exists(page):
    text = page.read_text()
    assert not missing_paths(text, REPO_PATH), "mentioned in the page but not in the repository"
    assert not missing_sections(text)


def test_every_docs_reference_in_the_code_exists():
    me = Path(__file__).resolve()    # its own examples below are meant to be missing
    bad = {_rel(p): m for p in CODE if p.resolve() != me
           and (m := missing_paths(p.read_text(), DOCS_PATH) + missing_sections(p.read_text()))}
    assert not bad


def test_nothing_cites_a_file_outside_the_repository():
    me = Path(__file__).resolve()
    bad = {}
    for p in PAGES + CODE:
        if p.resolve() == me:
            continue
        text = p.read_text()
        hits = [s for s in OUTSIDE if s in text]
        if p.name != "Makefile" and PARENT_SHARED in text:     # the Makefile's data-mirror fallback (CI layout)
            hits.append(PARENT_SHARED)
        if hits:
            bad[_rel(p)] = hits
    assert not bad


def test_the_docs_are_reachable_from_the_readme():
    linked = {(ROOT / t.partition("#")[0]).resolve() for t in LINK.findall(_prose((ROOT / "README.md").read_text()))}
    assert not [_rel(p) for p in PAGES[1:] if p.resolve() not in linked]


def test_the_checks_catch_what_they_are_for(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "method.md").write_text("# M\n\n## 1. Data\n\n```\n## 2. Not a heading\n```\n")
    page = tmp_path / "README.md"
    page.write_text("[ok](docs/method.md#1-data) [gone](docs/nothere.md) [anchor](docs/method.md#2-not-a-heading)\n"
                    "`[in code](docs/nothere.md)` ![img](docs/missing.png) [web](https://example.org/x)\n")
    assert broken_links(page, tmp_path) == [
        "README.md: docs/nothere.md (no such file in the repository)",
        "README.md: docs/method.md#2-not-a-heading (no heading #2-not-a-heading in method.md)",
        "README.md: docs/missing.png (no such file in the repository)"]
    code = "# see docs/method.md §1 and docs/method.md §2, docs/gone.md, https://x.org/docs/y.md, tests/docs/z.py"
    assert missing_paths(code, DOCS_PATH, tmp_path) == ["docs/gone.md"]
    assert missing_sections(code, tmp_path) == ["docs/method.md §2"]
    assert missing_paths("see `tests/nothere.py` and socialnav/Replay-v0", REPO_PATH, tmp_path) == ["tests/nothere.py"]
    assert slug("2b. Social-GAN .txt: 2.5 fps, `metres`") == "2b-social-gan-txt-25-fps-metres"
    assert slug("Ablations: why the paper's method stood still") == "ablations-why-the-papers-method-stood-still"


README_LINES = 120
HASH = re.compile(r"\b(?=[0-9a-f]*\d)(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b")
DATE = re.compile(r"\b20\d\d-\d\d-\d\d\b")
PROCESSOR = re.compile(r"\b(EPYC|Xeon|Zen ?\d|Ryzen|Core i\d)\b")


def outside_generated(text: str) -> str:
    """README without its generated blocks (``<!-- x:begin -->`` … ``<!-- x:end -->``)."""
    return re.sub(r"<!-- (\w+):begin -->.*?<!-- \1:end -->", "", text, flags=re.S)


def test_readme_is_short_and_names_no_commit_date_or_processor_outside_its_generated_blocks():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= README_LINES, f"README.md: {len(text.splitlines())} lines, at most {README_LINES}"
    prose = outside_generated(text)
    for what, pattern in (("commit hash", HASH), ("date", DATE), ("processor name", PROCESSOR)):
        found = pattern.findall(prose)
        assert not found, f"README.md names a {what} outside its generated blocks: {found[:3]} (the ledger has those)"


def test_the_readme_check_finds_what_it_must():
    block = "<!-- results:begin -->\nparams 51e8cdea19dc, 2026-12-25\n<!-- results:end -->"
    assert outside_generated(f"a\n{block}\nb") == "a\n\nb"
    assert HASH.findall("at 85a58fa the run") == ["85a58fa"] and not HASH.findall("a deadbeef-free make repro")
    assert DATE.findall("on 2026-12-25") and PROCESSOR.findall("an AMD EPYC")


LEDGER = ROOT / "docs" / "runs.md"
LEDGER_CELL = 200


def commits_of(tokens: set[str], root: Path = ROOT) -> set[str]:
    """Those of ``tokens`` that name a commit of the repository at ``root`` (one ``git cat-file`` for all)."""
    order = sorted(tokens)
    if not order:
        return set()
    out = subprocess.run(["git", "cat-file", "--batch-check"], cwd=root, capture_output=True, text=True, check=True,
                         input="".join(f"{t}^{{commit}}\n" for t in order)).stdout.splitlines()
    assert len(out) == len(order), out
    return {t for t, line in zip(order, out) if line.split()[1:2] == ["commit"]}


def test_no_commit_of_this_repository_outside_the_ledger():
    # A reference page states the current facts; which commit measured what is the ledger's (docs/runs.md).
    # Hex tokens that are not commits here (the upstream data's commits, blob ids, sha256 prefixes) stay.
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout: no commits to look up")
    texts = {_rel(p): outside_generated(p.read_text()) if p.name == "README.md" else p.read_text()
             for p in PAGES if p.resolve() != LEDGER.resolve()}
    tokens = {page: set(HASH.findall(text)) for page, text in texts.items()}
    commits = commits_of(set().union(*tokens.values()))
    found = {page: sorted(t & commits) for page, t in tokens.items() if t & commits}
    assert not found, f"commits of this repository outside docs/runs.md (move the measurement there): {found}"


def table_cells(text: str) -> list[str]:
    """Every cell of every Markdown table row of ``text`` (a ``|`` escaped as ``\\|`` stays inside its cell)."""
    return [cell.strip() for line in text.splitlines() if line.lstrip().startswith("|")
            for cell in re.split(r"(?<!\\)\|", line.strip().strip("|"))]


def test_every_ledger_cell_is_short():
    # The ledger's table holds each run's short facts; the long ones are its notes, under the tables.
    long = [f"{len(c)} chars: {c[:60]}…" for c in table_cells(LEDGER.read_text()) if len(c) > LEDGER_CELL]
    assert not long, f"docs/runs.md: {len(long)} table cells over {LEDGER_CELL} characters: {long[:3]}"


def test_the_ledger_checks_find_what_they_must():
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    if not head:
        pytest.skip("not a git checkout: no commits to look up")
    assert commits_of({head[:12], "0000000deadbeef"}) == {head[:12]}
    assert table_cells("| a | b \\| c |\n|---|---|\ntext | not a row") == ["a", "b \\| c", "---", "---"]


WRITES_PNG = re.compile(r"--(?:plot|screenshot)\s+(docs/[\w./-]+\.png)")


def test_every_picture_under_docs_is_written_by_a_named_command():
    # A figure in docs/ is generated: a command in the Makefile or in a page's code block writes it (`--plot`,
    # `--screenshot`), so it can be redrawn, never only pasted in.
    commands = (ROOT / "Makefile").read_text() + "".join(p.read_text() for p in PAGES)
    written = set(WRITES_PNG.findall(commands.replace("\\\n", " "))) | {readme.FIGURE.as_posix()}   # socialnav readme
    pictures = {p.relative_to(ROOT).as_posix() for p in (ROOT / "docs").rglob("*.png")}
    assert pictures and not pictures - written, f"no command writes {sorted(pictures - written)}"
