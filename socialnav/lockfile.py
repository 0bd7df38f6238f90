"""dvc.lock held in memory for one `socialnav repro` run (pipeline/tools/repro.py), rewritten whole after each stage.

DVC records a stage with ``dump_stages``: it re-reads the whole dvc.lock with ruamel's round-trip parser,
sets the stage's entry and writes the file back with ruamel's emitter, both pure Python. The benchmark's
lock ends with 195 stages (0.7 MB; 345 with every learned method), so a record took ≈ 9 s of a core (13–15 s
beside two training processes), on the critical path: while it ran no new stage started, and it took CPU from
the stages running beside it.

:class:`LockFile` reads the file once, with DVC's own reader (ruamel, YAML 1.2, so the data are what DVC
sees), keeps it, and after each stage writes it whole with libyaml's C emitter: ≈ 0.4 s for the same
file. The file is written atomically (:func:`socialnav.io.atomic_path`), so a killed run leaves the last
complete lock, never half of one. The entry is DVC's own (``dvc.stage.serialize.to_lockfile``) and goes
where ``dump_stages`` puts it: an existing stage keeps its place, a new one goes last, and a new file
starts with ``schema: '2.0'``. What differs is only the text's style (a long value stays on its key's
line; a float is written as ``1.0e-06`` where ruamel writes ``1e-06``): DVC reads the same data.

The C emitter (PyYAML) resolves plain scalars by YAML 1.1, DVC's reader by YAML 1.2. :class:`_Dumper`
therefore quotes every string either one would read as something else: a string such as ``1e-06`` or
``0o17``, a number in YAML 1.2 only, is quoted, and so is ``on``, a boolean in YAML 1.1 only.
"""

from __future__ import annotations

import re
from collections import OrderedDict
from pathlib import Path
from typing import Any

import yaml

from socialnav.io import atomic_path

try:
    from yaml import CSafeDumper as _Base  # libyaml's emitter, where PyYAML was built with it (its wheels are)
except ImportError:                            # pragma: no cover - the same text, in pure Python
    from yaml import SafeDumper as _Base  # type: ignore[assignment]


class _Dumper(_Base):
    """PyYAML's safe dumper that also quotes the strings YAML 1.2 (DVC's reader) resolves to a number, and writes
    an OrderedDict (``to_lockfile``'s entries) as a plain mapping in its order, as DVC's own dumper does."""


_Dumper.add_representer(OrderedDict, _Dumper.represent_dict)


# The YAML 1.2 core schema's numbers that YAML 1.1 reads as strings (1.1's own resolvers quote every other
# non-string: its booleans, nulls, ints and floats include 1.2's).
_Dumper.add_implicit_resolver("tag:yaml.org,2002:float",
                              re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$"),
                              list("-+.0123456789"))
_Dumper.add_implicit_resolver("tag:yaml.org,2002:int", re.compile(r"^0o[0-7]+$"), ["0"])


def dumps(data: Any) -> str:
    """``data`` as block-style YAML whose every scalar reads back the same with YAML 1.2 and 1.1."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False, allow_unicode=True)


def _read(path: Path) -> dict:
    """dvc.lock as DVC reads it (``dvc.utils.serialize.load_yaml``: ruamel's safe loader, YAML 1.2); {} if absent."""
    from dvc.utils.serialize import load_yaml

    return dict(load_yaml(str(path))) if path.exists() else {}


class LockFile:
    """One dvc.lock, read on first use and kept for the run (module docstring)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._data: dict | None = None

    def put(self, entry: dict) -> None:
        """Set the stages of ``entry`` (``{name: lock entry}``, as ``to_lockfile`` returns it) and write the file."""
        if self._data is None:
            self._data = _read(self.path)
        data: dict[str, Any] = dict(self._data) if self._data else {"schema": "2.0"}   # a new file: the schema first
        data["stages"] = {**data.get("stages", {}), **entry}                             # a known stage keeps its place
        text = dumps(data)
        with atomic_path(self.path) as tmp:
            tmp.write_text(text, encoding="utf-8")
        self._data = data                          # kept only once written: a failed put leaves both as they were
