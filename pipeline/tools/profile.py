"""Command `profile`: write a params profile's values into params.yaml, keeping its comments (not a DVC stage).

A profile (``profiles/*.yaml``) is a few keys of params.yaml with other values, e.g. the paper's
protocol (``profiles/paper.yaml``). ``socialnav profile profiles/paper.yaml`` puts them in place,
line by line, in params.yaml — everything else, comments included, stays as it is — and checks the
result validates; ``make repro PROFILE=profiles/paper.yaml`` does that and runs the pipeline. Going
back is ``git checkout params.yaml`` (DVC's cache keeps the outputs of both).

A map in a profile merges key by key (``eval: {datasets: {zara: [...]}}`` changes zara's scenes and keeps
the other datasets). To replace a map whole, so that a profile can also remove keys, give it the key
``_replace: true``: ``eval: {datasets: {_replace: true, zara: [crowds_zara01]}}`` leaves zara the only
evaluation dataset.
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from socialnav.config import ConfigError, load_params, read_yaml
from socialnav.errors import InputError
from socialnav.io import atomic_path

_KEY = re.compile(r"^(?P<indent> *)(?P<key>[A-Za-z_][A-Za-z0-9_.-]*):(?P<rest>.*)$")


REPLACE = "_replace"   # a profile map with `_replace: true` replaces params.yaml's map instead of merging into it


def leaves(tree: dict, prefix: tuple[str, ...] = ()) -> list[tuple[tuple[str, ...], object]]:
    """The ``(key path, value)`` of every leaf of a nested mapping; a mapping with ``_replace: true`` is one leaf
    (without that key)."""
    out = []
    for key, value in tree.items():
        if isinstance(value, dict) and REPLACE in value:
            if value[REPLACE] is not True:
                raise InputError(f"{'.'.join((*prefix, str(key), REPLACE))}: expected true (replace the whole map) "
                                 f"or no {REPLACE} key (merge key by key), got {value[REPLACE]!r}")
            out.append(((*prefix, str(key)), {k: v for k, v in value.items() if k != REPLACE}))
        elif isinstance(value, dict) and value:
            out += leaves(value, (*prefix, str(key)))
        else:
            out.append(((*prefix, str(key)), value))
    return out


def _comment(rest: str) -> str:
    """The trailing `` # ...`` of a line's value part (params.yaml's values hold no '#')."""
    m = re.search(r"\s+#.*$", rest)
    return m.group(0).rstrip("\n") if m else ""


def _merged(tree: dict, path: tuple[str, ...], value: object) -> dict:
    """A copy of ``tree`` with ``value`` at ``path`` (the maps on the way created as needed)."""
    out = dict(tree)
    head, *tail = path
    below = out.get(head)
    out[head] = _merged(below if isinstance(below, dict) else {}, tuple(tail), value) if tail else value
    return out


def set_value(lines: list[str], path: tuple[str, ...], value: object, source: Path) -> list[str]:
    """``lines`` of a YAML file with the value at ``path`` replaced (one line, flow style, its comment kept)."""
    start, end, indent = 0, len(lines), 0
    for depth, key in enumerate(path):
        hit = None
        for i in range(start, end):
            m = _KEY.match(lines[i])
            if m and len(m["indent"]) == indent and m["key"] == key:
                hit = (i, m)
                break
        if hit is None:
            raise InputError(f"{source}: params.yaml has no key {'.'.join(path)} (a profile may only give keys "
                             "that params.yaml spells)")
        i, m = hit
        block_end = i + 1
        while block_end < end:
            line = lines[block_end]
            stripped = line.strip()
            if stripped and not stripped.startswith("#") and len(line) - len(line.lstrip(" ")) <= indent:
                break
            block_end += 1
        while block_end > i + 1 and not lines[block_end - 1].strip():        # keep blank lines after the block
            block_end -= 1
        if depth < len(path) - 1:
            children = [len(ln) - len(ln.lstrip(" ")) for ln in lines[i + 1:block_end]
                        if ln.strip() and not ln.strip().startswith("#")]
            if children:
                start, end, indent = i + 1, block_end, min(children)
                continue
            # A map written on its key's line (``budget: {}``, ``a: {b: 1}``): the rest of the path merges into it.
            rest = m["rest"].removesuffix(_comment(m["rest"]))
            try:
                inline = yaml.safe_load(rest) if rest.strip() else None
            except yaml.YAMLError:
                inline = None
            if not isinstance(inline, dict):
                raise InputError(f"{source}: params.yaml key {'.'.join(path[:depth + 1])} has no keys below it")
            value = _merged(inline, path[depth + 1:], value)
        flow = yaml.safe_dump(value, default_flow_style=True, width=10**6, sort_keys=False).strip()
        flow = flow.removesuffix("\n...").removesuffix(" ...")
        new = f"{m['indent']}{key}: {flow}"
        comment = _comment(m["rest"])
        if comment:                      # the comment stays in its column (or one space after a longer value)
            column = len(lines[i].rstrip("\n")) - len(comment.lstrip())
            new = (new.ljust(column) if len(new) < column else new + "  ") + comment.lstrip()
        return lines[:i] + [new + "\n"] + lines[block_end:]
    raise AssertionError("unreachable")


def run(profile: Path, params_path: Path = Path("params.yaml")) -> list[str]:
    """Write ``profile``'s values into ``params_path`` (validated first); the dotted keys it changed."""
    profile, params_path = Path(profile), Path(params_path)
    try:
        overrides = read_yaml(profile)
    except ConfigError as e:
        raise InputError(str(e)) from None
    if not isinstance(overrides, dict) or not overrides:
        raise InputError(f"{profile}: expected a mapping of params.yaml sections and keys")
    text = params_path.read_text(encoding="utf-8")
    lines = text.splitlines(keepends=True)
    changed = []
    for path, value in leaves(overrides):
        lines = set_value(lines, path, value, profile)
        changed.append(".".join(path))
    new = "".join(lines)
    check = params_path.with_name(f".{params_path.name}.profile-check.yaml")
    try:
        check.write_text(new, encoding="utf-8")
        load_params(check)
    except ConfigError as e:
        raise InputError(f"{profile}: params.yaml with this profile does not validate:\n{e}") from None
    finally:
        check.unlink(missing_ok=True)
    with atomic_path(params_path) as tmp:
        tmp.write_text(new, encoding="utf-8")
    print(f"{params_path}: {len(changed)} key(s) from {profile}: {', '.join(changed)}")
    return changed
