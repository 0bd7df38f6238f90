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

from pathlib import Path

from socialnav.config import ConfigError, load_params, read_yaml
from socialnav.errors import InputError
from socialnav.io import atomic_path
from socialnav.params_edit import set_value

REPLACE = "_replace"   # a profile map with `_replace: true` replaces params.yaml's map instead of merging into it


def leaves(tree: dict, prefix: tuple[str, ...] = ()) -> list[tuple[tuple[str, ...], object]]:
    """The ``(key path, value)`` of every leaf of a nested mapping; a mapping with ``_replace: true`` is one leaf
    (without that key)."""
    out: list[tuple[tuple[str, ...], object]] = []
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
