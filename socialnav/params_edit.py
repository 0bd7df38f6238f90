"""Edit params.yaml in place, line by line, keeping its comments: what ``socialnav profile`` and ``socialnav
replicate`` write with (:func:`set_value`). No stage reads this module."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from socialnav.errors import InputError

_KEY = re.compile(r"^(?P<indent> *)(?P<key>[A-Za-z_][A-Za-z0-9_.-]*):(?P<rest>.*)$")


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
            depth_here = len(line) - len(line.lstrip(" "))
            # A block sequence may sit at its key's own indent (``seeds:`` then ``- 0``, as yaml.safe_dump writes).
            item = depth_here == indent and (stripped == "-" or stripped.startswith("- "))
            if stripped and not stripped.startswith("#") and depth_here <= indent and not item:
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
