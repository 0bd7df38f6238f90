"""The import graph of socialnav/: no file imports a higher layer, and no import circle.

Every import statement counts, also one inside a function or under ``TYPE_CHECKING``: an arrow the code can
take is an arrow. The layers are listed here bottom up; a new module must be placed in one (the test names it).
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# Bottom up: a module may import its own layer and the ones below. A prefix names a module or a package.
LAYERS = [
    # pure data, no numpy / torch at import (floatpath imports them only in its checks)
    ("socialnav", "socialnav.errors", "socialnav.floatpath", "socialnav.io", "socialnav.methods",
     "socialnav.lockfile", "socialnav.stages"),           # ... the runner's dvc.lock writer, dvc.yaml's stage names
    # the schema, its reader and writer, run ids; the sections' models that live beside the code reading them
    ("socialnav.config", "socialnav.params_edit", "socialnav.irl.params", "socialnav.il.params", "socialnav.rl.params",
     "socialnav.control.params"),
    ("socialnav.data",),
    ("socialnav.artifacts",),
    ("socialnav.env",),
    ("socialnav.features",),
    ("socialnav.rl",),
    ("socialnav.demos",),                                 # the SVF and the demonstrations every trainer reads
    ("socialnav.training",),                               # the training layer: protocol, loop, shared rows
    ("socialnav.selection",),                              # checkpoint selection, for every trainer
    ("socialnav.irl", "socialnav.il"),                     # the trainers
    ("socialnav.runs", "socialnav.control"),
    ("socialnav.eval",),
    ("socialnav.viz", "socialnav.gym"),
    ("socialnav.report",),
]


def _modules() -> dict[str, Path]:
    mods = {}
    for path in sorted((ROOT / "socialnav").rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    return mods


def import_graph() -> dict[str, set[str]]:
    """``{module: the socialnav modules (and 'pipeline' packages) it imports}``; ``from a import b`` where b is a
    submodule is an arrow to the submodule, otherwise to ``a``."""
    mods = _modules()
    graph: dict[str, set[str]] = defaultdict(set)
    for mod, path in mods.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            for t in targets:
                if t.split(".")[0] == "pipeline":
                    graph[mod].add(t)
                while t and t not in mods:          # `import socialnav.x.y` of a name inside a module
                    t = t.rpartition(".")[0]
                if t.startswith("socialnav") and t != mod:
                    graph[mod].add(t)
        graph.setdefault(mod, set())
    return dict(graph)


def layer_of(mod: str) -> int:
    """The layer of the longest prefix that names ``mod`` or a package above it; KeyError if none does."""
    best = max(((len(p), i) for i, layer in enumerate(LAYERS) for p in layer if mod == p or mod.startswith(p + ".")),
               default=None)
    if best is None or (best[0] == len("socialnav") and mod != "socialnav"):
        raise KeyError(mod)
    return best[1]


def strongly_connected(graph: dict[str, set[str]]) -> list[set[str]]:
    """The import circles: the strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[set[str]] = []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next((w for w in it if w in graph), None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = set()
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.add(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(comp)
    return out


def test_every_module_has_a_layer():
    unplaced = []
    for m in _modules():
        try:
            layer_of(m)
        except KeyError:
            unplaced.append(m)
    assert not unplaced, f"place these modules in a layer of LAYERS: {unplaced}"


def test_no_module_imports_a_higher_layer_nor_the_pipeline():
    bad = [f"{a} (layer {layer_of(a)}) imports {b}" + ("" if b.startswith("pipeline") else f" (layer {layer_of(b)})")
           for a, targets in import_graph().items() for b in sorted(targets)
           if b.startswith("pipeline") or layer_of(b) > layer_of(a)]
    assert not bad, "\n".join(bad)


def test_no_import_circle():
    circles = [sorted(c) for c in strongly_connected(import_graph())]
    assert not circles, circles


@pytest.mark.parametrize(("graph", "want"), [
    ({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}, [{"a", "b", "c"}]),
    ({"a": {"b"}, "b": set(), "c": {"c"}}, []),
    ({"a": {"b"}, "b": {"a"}, "c": {"d"}, "d": {"c"}}, [{"a", "b"}, {"c", "d"}]),
])
def test_the_circle_finder_on_known_graphs(graph, want):
    assert sorted(map(sorted, strongly_connected(graph))) == sorted(map(sorted, want))


def test_the_checks_see_an_upward_arrow_and_the_old_circle():
    # The arrows of 8b8a9c7 (issue 28): irl/medirl -> runs is upward, and the five files made one circle.
    assert layer_of("socialnav.runs") > layer_of("socialnav.irl.medirl")
    old = {"socialnav.il.adversarial": {"socialnav.il.demos", "socialnav.irl.medirl"},
           "socialnav.il.bc": {"socialnav.il.demos", "socialnav.irl.medirl"},
           "socialnav.il.demos": {"socialnav.irl.medirl"},
           "socialnav.irl.medirl": {"socialnav.runs"},
           "socialnav.runs": {"socialnav.il.adversarial", "socialnav.il.bc", "socialnav.irl.medirl"}}
    assert strongly_connected(old) == [set(old)]


@pytest.mark.parametrize("package", ["config", "io", "artifacts"])
def test_the_split_modules_stay_short(package):
    # Each was one file holding several jobs; split along them, a file over 400 lines is the next split.
    long = {p.name: n for p in sorted((ROOT / "socialnav" / package).glob("*.py"))
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > 400}
    assert not long, long
