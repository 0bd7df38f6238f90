"""The params file reader: a hardened YAML loader and the validation of params.yaml against the schema.

:func:`read_yaml` / :func:`parse_yaml` read YAML with :class:`_ParamsLoader`'s rules (a size limit, no alias bomb,
no key given twice, no merge key, scalar keys only); :func:`load_params` validates the result as
:class:`socialnav.config.Params` (the schema) and names every bad key in one :class:`ConfigError`.
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import yaml
from pydantic import ValidationError

from socialnav.config.params import Params
from socialnav.errors import shown
from socialnav.io import decode_text, read_bytes


def _short(value: object, limit: int = 200) -> str:
    """``repr(value)`` cut to ``limit`` characters (error messages never echo a whole input)."""
    return shown(value, limit)


class ConfigError(ValueError):
    """A params file that does not validate; the message names every bad key."""


MAX_ERRORS = 20                 # error lines printed for one params file (the rest are counted)
MAX_LINE = 400                  # characters of one error line
MAX_PARAMS_BYTES = 1 << 20      # a params file is a few kilobytes; more is not a params file
MAX_YAML_VALUES = 100_000       # values of a params file once its aliases are expanded (the default: ~400)


def _loc(parts: tuple) -> str:
    """A pydantic error location as a key path: ``eval.datasets['a b']``; a dict key's own error ends in '(key)'."""
    out = ""
    for part in parts:
        if part == "[key]":
            out += " (key)"
        elif isinstance(part, int) or (isinstance(part, str) and re.fullmatch(r"[A-Za-z0-9_]+", part)):
            out += f".{part}" if out else str(part)
        else:
            out += f"[{_short(part, 80)}]"
    return out


def _cut(line: str) -> str:
    line = " ".join(line.split())       # one line, whatever the input held
    return line if len(line) <= MAX_LINE else line[:MAX_LINE - 3] + "..."


def _format_errors(path: Path, err: ValidationError) -> str:
    lines = [f"{path}: invalid parameters"]
    errors = err.errors()
    for e in errors[:MAX_ERRORS]:
        key = _loc(tuple(e["loc"]))
        if e["type"] == "extra_forbidden":
            line = f"{key}: unknown key (misspelt?)"
        elif not key:   # a check across sections: its message names the keys
            line = e["msg"].removeprefix("Value error, ")
        else:
            line = f"{key}: {e['msg'].removeprefix('Value error, ')} (got {_short(e.get('input'), 120)})"
        lines.append("  " + _cut(line))
    if len(errors) > MAX_ERRORS:
        lines.append(f"  ... and {len(errors) - MAX_ERRORS} more errors")
    return "\n".join(lines)


def _expanded_size(root: yaml.Node, limit: int) -> int:
    """Values (scalars, lists, mappings) of a composed YAML document once every alias is expanded.

    Counted on the node graph, where an alias is a second reference to its node: nothing is
    expanded. Raises ComposerError where the count passes ``limit`` (an alias bomb) or an alias
    refers to a node that contains it (a recursive alias).
    """
    sizes: dict[int, int] = {}
    open_nodes: set[int] = set()

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in open_nodes:
            raise yaml.composer.ComposerError(None, None, "a recursive alias (it refers to a value that holds it); "
                                              "expected a params file of plain values", node.start_mark)
        open_nodes.add(key)
        if isinstance(node, yaml.SequenceNode):
            n = 1 + sum(size(child) for child in node.value)
        elif isinstance(node, yaml.MappingNode):
            n = 1 + sum(size(k) + size(v) for k, v in node.value)
        else:
            n = 1
        open_nodes.discard(key)
        sizes[key] = n
        if n > limit:
            raise yaml.composer.ComposerError(
                None, None, f"its aliases would expand it to more than {limit} values (an alias bomb?); expected "
                "a params file of a few hundred values", node.start_mark)
        return n

    return size(root)


class _ParamsLoader(yaml.SafeLoader):
    """YAML's safe loader for params files.

    - aliases are counted before anything is built: more than :data:`MAX_YAML_VALUES` values once
      expanded, or a recursive alias, is an error (an alias bomb never reaches pydantic or a message);
    - merge keys (``<<: *base``) work, and a key given after them overrides the merged one;
    - a key given twice in one mapping is an error (DVC refuses such a file too);
    - a key must be a plain value (a name or a number), not a list or a mapping (``? [1, 2]``).
    """

    def compose_document(self) -> yaml.Node:
        node = super().compose_document()
        if node is not None:
            _expanded_size(node, MAX_YAML_VALUES)
        return node

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        if isinstance(node, yaml.MappingNode):
            seen: dict[object, int] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue                  # `<<:` merges; flatten_mapping (below) checks its value
                if not isinstance(key_node, yaml.ScalarNode):
                    kind = "list" if isinstance(key_node, yaml.SequenceNode) else "mapping"
                    raise yaml.constructor.ConstructorError(
                        None, None, f"a key that is a {kind}; expected a plain key (a name or a number)",
                        key_node.start_mark)
                key = self.construct_object(key_node, deep=True)
                line = key_node.start_mark.line + 1
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key {_short(key, 80)} given twice (lines {seen[key]} and {line}); the second "
                        "would silently replace the first", key_node.start_mark)
                seen[key] = line
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: str | Path) -> object:
    """A YAML file's content (:class:`_ParamsLoader`'s rules); ConfigError naming the file otherwise."""
    path = Path(path)
    data = read_bytes(path, "a params file", missing="params file not found", error=ConfigError)
    if len(data) > MAX_PARAMS_BYTES:
        raise ConfigError(f"{path}: {len(data)} bytes, larger than {MAX_PARAMS_BYTES} (1 MiB); expected a params file "
                          "of a few kilobytes")
    text = decode_text(data, path, "a params file", error=ConfigError, encoding="utf-8-sig")
    return parse_yaml(text, str(path))


def parse_yaml(text: str, name: str) -> object:
    """YAML ``text`` read with :class:`_ParamsLoader`'s rules; ConfigError starting with ``name`` otherwise."""
    stream = io.StringIO(text)
    stream.name = name                                 # YAML's messages name the file
    try:
        return yaml.load(stream, Loader=_ParamsLoader)   # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as e:
        raise ConfigError(f"{name}: not valid YAML: {_cut_yaml(e)}") from None
    except RecursionError:
        raise ConfigError(f"{name}: not valid YAML: nested too deeply; expected a params file of sections and "
                          "keys") from None
    except (ValueError, TypeError, OverflowError) as e:   # an integer of > 4300 digits, say
        raise ConfigError(f"{name}: not valid YAML: {_cut(str(e))}") from None


def validation_message(where: str, err: ValidationError) -> str:
    """The lines of a ValidationError as :func:`load_params` prints them (keys named, input cut)."""
    return _format_errors(Path(where), err)


def _cut_yaml(err: yaml.YAMLError) -> str:
    """A YAML error's message, every line cut to :data:`MAX_LINE` characters."""
    return "\n".join(_cut(line) for line in str(err).splitlines() if line.strip())


def load_params(path: str | Path = "params.yaml") -> Params:
    """Read and validate a params file; raise ConfigError naming the bad keys.

    An empty file is an error, not "all defaults": a truncated or wiped params.yaml must not
    run the pipeline silently (write ``{}`` for every default).
    """
    path = Path(path)
    from socialnav.methods import PLUGIN_ERRORS

    if PLUGIN_ERRORS:   # the registry's methods are what the params are checked against: a broken plugin first
        more = f" (and {len(PLUGIN_ERRORS) - 1} more)" if len(PLUGIN_ERRORS) > 1 else ""
        raise ConfigError(PLUGIN_ERRORS[0] + more)
    raw = read_yaml(path)
    if raw is None:
        raise ConfigError(f"{path}: empty params file (expected a mapping of sections; `{{}}` for all defaults)")
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: expected a mapping of sections, got {type(raw).__name__}")
    try:
        return Params.model_validate(raw)
    except ValidationError as e:
        raise ConfigError(_format_errors(path, e)) from None
