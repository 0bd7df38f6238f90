"""The file names of the layout, the JSON reader, and the strict validation of a JSON artifact by its dataclass."""

from __future__ import annotations

import dataclasses
import json
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TypeVar, cast, get_args, get_origin, get_type_hints

from pydantic import (
    AfterValidator,
    StrictFloat,
    StrictStr,
    TypeAdapter,
    ValidationError,
)
from pydantic_core import ErrorDetails, PydanticCustomError

from socialnav.errors import InputError
from socialnav.io import (
    read_text,
)
from socialnav.methods import SELECTION_RULES

if TYPE_CHECKING:  # pragma: no cover
    pass


SELECT_BY = tuple(SELECTION_RULES)   # the selection rules (socialnav.methods, socialnav.selection)
# The columns every trainer writes (the policy solver's losses under neutral names: A2C's or PPO's); a trainer may
# add its own after them (the same in every row). No timings: same run, same bytes.
HISTORY_COLUMNS = ("iteration", "svf_diff", "mean_return", "goal_rate", "collision_rate", "timeout_rate",
                   "solver_policy_loss", "solver_value_loss", "solver_entropy")
CHECKPOINT_DIR = "checkpoints"
CHECKPOINT_REMEDY = ("delete it (and the later ones) and rerun `socialnav train`: it resumes from the last good "
                     "checkpoint")
HISTORY_FILE = "history.tsv"
RUN_FILE = "run.json"
LOCK_FILE = ".socialnav.lock"   # .dvcignore'd: never part of an output's hash
SELECTION_FILE = "selected.json"
EPISODES_FILE = "episodes.parquet"
EPISODES_DIGEST_KEY = "episodes_sha256"   # in metrics.json: the sha256 of the episodes.parquet beside it
METRICS_FILE = "metrics.json"
RECORDINGS_INDEX = "index.parquet"
METRIC_STATS = ("mean", "boot_lo", "boot_hi", "seed_lo", "seed_hi", "n_seeds", "per_seed")


def read_json(path: str | Path) -> dict:
    """A JSON object from ``path``; InputError naming the file if it is missing, unreadable or not an object."""
    path = Path(path)
    text = read_text(path, "a JSON file", encoding="utf-8-sig")   # a BOM (a hand edit) is dropped
    try:
        obj = json.loads(text)
    except (ValueError, RecursionError) as e:   # JSONDecodeError, an integer of > 4300 digits, deep nesting
        raise InputError(f"{path}: not valid JSON: {' '.join(str(e).split()) or type(e).__name__}") from None
    if not isinstance(obj, dict):
        raise InputError(f"{path}: expected a JSON object, got {type(obj).__name__}")
    return obj


# ----------------------------------------------------------------------------- JSON validation
# The field types of a JSON artifact's dataclass: strict (a bool is not an int, "3" is not 3), an int is a float.
Number = StrictFloat
T = TypeVar("T")


def expected(text: str) -> PydanticCustomError:
    """A validation error whose message is ``text`` (``expected ...``), for an ``Annotated`` validator to raise."""
    return PydanticCustomError("socialnav", "{text}", {"text": text})


def _sha256(value: str) -> str:
    if len(value) != 64 or any(c not in "0123456789abcdef" for c in value):
        raise expected(f"expected a sha256 (64 hex digits), got {value[:80]!r}")
    return value


Sha256 = Annotated[StrictStr, AfterValidator(_sha256)]


@cache
def _adapter(kind: type) -> TypeAdapter:
    return TypeAdapter(kind)


def validate_json(kind: type[T], obj: dict, path: Path) -> T:
    """``obj`` (a JSON object read from ``path``) as the dataclass ``kind``, validated by pydantic against its field
    types (and its ``__post_init__``); InputError naming the file, the first bad key and what was expected."""
    try:
        return _adapter(cast(type, kind)).validate_python(obj)   # cast: mypy does not see type[T] as Hashable
    except ValidationError as e:
        raise InputError(f"{path}: {_describe(kind, e.errors()[0])}") from None


def _plain(kind: Any) -> Any:
    while get_origin(kind) is Annotated:
        kind = get_args(kind)[0]
    return kind


def _describe(kind: type, error: ErrorDetails) -> str:
    """``key <where>: expected <what>, got <value>`` of one pydantic error, ``<where>`` as ``seeds['0'].'iteration'``
    (JSON keys as written), ``<what>`` from the error or else from the type the key has in ``kind``."""
    loc = [part for part in error["loc"] if part != "[key]"]     # a bad dict key: named by the key itself
    where: list[str] = []
    here: Any = kind
    for part in loc:
        here = _plain(here)
        if dataclasses.is_dataclass(here):
            where.append(repr(part) if not where else f".{part!r}")
            here = get_type_hints(here, include_extras=True)[cast(str, part)]   # a dataclass's key: a field name
        else:   # a dict (its value type) or a list/tuple (its item type)
            where.append(f"[{part!r}]")
            args = get_args(here)
            here = args[-1] if get_origin(here) is dict else (args[0] if args else Any)
    if len(where) > 1 and where[0].startswith("'"):
        where[0] = where[0][1:-1]          # seeds['0'], not 'seeds'['0']
    key = f"key {''.join(where)}: " if where else ""
    kind_, ctx, got = error["type"], error.get("ctx") or {}, repr(error.get("input"))[:80]
    if kind_ == "socialnav":
        return key + ctx["text"]
    if kind_ == "value_error":      # __post_init__: its message names the key
        return key + str(ctx["error"])
    if kind_ == "greater_than_equal":
        return f"{key}expected >= {ctx['ge']}, got {got}"
    what = _type_name(here)
    return f"{key}expected {what}, got nothing (missing)" if kind_ == "missing" else f"{key}expected {what}, got {got}"


def _type_name(kind: Any) -> str:
    kind = _plain(kind)
    if dataclasses.is_dataclass(kind):
        return f"an object {{{', '.join(f.name for f in dataclasses.fields(kind))}}}"
    kind = get_origin(kind) or kind
    return {int: "int", float: "int/float", str: "str", bool: "bool", dict: "dict", list: "list",
            tuple: "list"}.get(kind, getattr(kind, "__name__", str(kind)))
