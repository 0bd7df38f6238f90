"""Command `dvc-deps`: every stage's code deps in dvc.yaml, derived from the code (not a DVC stage).

A stage runs ``socialnav <command>``, which calls ``pipeline/<command>.py``. The code it can execute is that file
plus the transitive closure of its ``import`` statements inside ``socialnav`` and ``pipeline`` (:func:`closure`:
found statically, so imports inside functions count too; a docstring-only ``__init__.py`` executes nothing).
Its code deps are the smallest list of files and folders that covers the closure exactly (:func:`code_deps`): a
folder where the stage executes every file under it, otherwise the files. ``socialnav dvc-deps`` writes them into
dvc.yaml in place of the stage's code deps (its data deps, params, outs and comments stay as they are);
``--check`` changes nothing and exits 1 when dvc.yaml differs, which ``tests/pipeline/test_dvc_deps.py`` runs. So
the dependency blocks are spelt once, by the imports, and a moved module or a new import cannot leave a stage
stale.
"""

from __future__ import annotations

import ast
import re
from functools import cache
from pathlib import Path

from socialnav.errors import InputError
from socialnav.io import atomic_path, read_text

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("socialnav", "pipeline")
# pipeline/cli.py only parses arguments (and fills a stage's key from $DVC_STAGE into its placeholders): not a dep.
NOT_DEPS = (Path("pipeline/cli.py"),)


def _module_file(name: str, root: Path) -> Path | None:
    """The file of module ``name`` in ``root`` (a package: its __init__.py), or None."""
    base = root.joinpath(*name.split("."))
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    return None


@cache   # one parse a file per process: every stage's closure walks the same modules
def imports(path: Path, root: Path = ROOT) -> frozenset[str]:
    """Every module name an ``import`` statement in ``path`` may load (anywhere in the file)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)    # `from pkg import submodule`
    # Imports by name from the registry: build_trainer's trainers, make_controller's controller classes.
    if path == root / "socialnav" / "runs.py":
        from socialnav.methods import TRAINERS

        out.update(t.factory.partition(":")[0] for t in TRAINERS.values())
    if path == root / "socialnav" / "control" / "registry.py":
        from socialnav.methods import BASELINES

        out.update(b.factory.partition(":")[0] for b in BASELINES.values() if b.factory)
    return frozenset(n for n in out if n.split(".")[0] in PACKAGES)


@cache
def executes_code(path: Path) -> bool:
    """False for a docstring-only ``__init__.py`` (importing it runs nothing)."""
    body = ast.parse(path.read_text(encoding="utf-8")).body
    return not (path.name == "__init__.py" and all(isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant)
                                                   for n in body))


def closure(entry: Path, root: Path = ROOT) -> set[Path]:
    """The repository files (relative to ``root``) that running ``entry`` can execute."""
    seen: set[Path] = set()
    todo = [entry]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for name in imports(path, root):
            parts = name.split(".")
            for i in range(1, len(parts) + 1):          # importing a.b.c runs a/__init__, a/b/__init__, a/b/c
                f = _module_file(".".join(parts[:i]), root)
                if f is not None and f not in seen:
                    todo.append(f)
    return {p.relative_to(root) for p in seen if executes_code(p)}


def _executing(folder: Path, root: Path) -> set[Path]:
    return {p.relative_to(root) for p in (root / folder).rglob("*.py") if executes_code(p)}


def code_deps(entry: Path, root: Path = ROOT) -> list[str]:
    """The code deps of a stage whose command is ``entry`` (relative to ``root``): the closure's files, a folder
    in place of its files where every file under it that executes code is in the closure (the packages' top
    folders are never collapsed), ``entry`` first, then in path order."""
    files = closure(root / entry, root) - set(NOT_DEPS)
    out: list[str] = []

    def visit(folder: Path, top: bool) -> None:
        under = _executing(folder, root)
        if not top and len(under) > 1 and under <= files:
            out.append(folder.as_posix())
            return
        for path in sorted((root / folder).iterdir()):
            rel = path.relative_to(root)
            if path.is_dir() and path.name != "__pycache__":
                visit(rel, False)
            elif rel in files:
                out.append(rel.as_posix())

    for package in PACKAGES:
        visit(Path(package), True)
    return [entry.as_posix(), *(d for d in out if d != entry.as_posix())]


def _is_code(dep: str) -> bool:
    return dep.split("/")[0] in PACKAGES


_STAGE = re.compile(r"^  (?P<name>[a-z_]+):")
_ITEM = re.compile(r"^(?P<indent> +)- (?P<dep>[^\s#]+)")


def rewrite(text: str, root: Path = ROOT, where: str = "dvc.yaml") -> str:
    """``text`` (a dvc.yaml) with each stage's code deps replaced by :func:`code_deps` of its command, after its
    other deps; InputError naming the stage when its command names no ``pipeline/<command>.py``."""
    lines = text.splitlines(keepends=True)
    out: list[str] = []
    stage = entry = None
    i = 0
    while i < len(lines):
        line = lines[i]
        m = _STAGE.match(line)
        if m:
            stage, entry = m["name"], None
        cmd = re.match(r"^ +cmd: (?:>-\s*)?(?P<rest>.*)$", line)
        if cmd is not None and stage is not None:
            words = (cmd["rest"] or lines[i + 1]).split()
            if len(words) < 2 or words[0] != "socialnav":
                raise InputError(f"{where}: stage {stage}: expected a command `socialnav <command> ...`")
            entry = Path("pipeline") / f"{words[1].replace('-', '_')}.py"
            if not (root / entry).is_file():
                raise InputError(f"{where}: stage {stage}: {entry} does not exist")
        if re.match(r"^ +deps:", line) and stage is not None:
            if entry is None:
                raise InputError(f"{where}: stage {stage}: deps before its cmd; expected cmd first")
            out.append(line)
            i += 1
            indent = None
            while i < len(lines):
                item = _ITEM.match(lines[i])
                if item is None or (indent is not None and item["indent"] != indent):
                    break
                indent = item["indent"]
                if not _is_code(item["dep"]):
                    out.append(lines[i])
                i += 1
            out += [f"{indent}- {d}\n" for d in code_deps(entry, root)]
            continue
        out.append(line)
        i += 1
    return "".join(out)


def run(dvc_yaml: Path = Path("dvc.yaml"), check: bool = False) -> int:
    """Rewrite ``dvc_yaml``'s code deps (atomically), or with ``check`` only compare: 1 when they differ."""
    dvc_yaml = Path(dvc_yaml)
    text = read_text(dvc_yaml, "dvc.yaml")
    new = rewrite(text, dvc_yaml.resolve().parent, str(dvc_yaml))
    if check:
        if new != text:
            print(f"{dvc_yaml}: code deps differ from the imports; run `socialnav dvc-deps` to rewrite them")
            return 1
        print(f"{dvc_yaml}: every stage's code deps are its imports")
        return 0
    if new != text:
        with atomic_path(dvc_yaml) as tmp:
            tmp.write_text(new, encoding="utf-8")
        print(f"{dvc_yaml}: code deps rewritten from the imports")
    else:
        print(f"{dvc_yaml}: already current")
    return 0
