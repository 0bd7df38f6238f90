"""``<models>/<method>/selected.json``: each seed's chosen checkpoint."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

from pydantic import (
    BeforeValidator,
    Field,
    StrictInt,
    StrictStr,
)

from socialnav.errors import InputError
from socialnav.io import (
    check_json_digest,
    with_json_digest,
    write_json,
)

if TYPE_CHECKING:  # pragma: no cover
    pass
from socialnav.artifacts.base import SELECT_BY, Number, Sha256, expected, read_json, validate_json
from socialnav.artifacts.runs import run_folder


@dataclass(frozen=True)
class SeedChoice:
    """The iteration kept for one seed, with the history values it was chosen by, the sha256 of its checkpoint
    and the fingerprint of its run (``evaluate`` uses nothing else: socialnav.selection.checked.verified_checkpoints).
    The field types are what ``selected.json`` must hold (:func:`validate_json`)."""

    iteration: Annotated[StrictInt, Field(ge=0)]
    svf_diff: Number
    goal_rate: Number
    checkpoint_sha256: Sha256
    fingerprint: StrictStr


def _seed_key(key: object) -> object:
    """A seed as a key of ``selected.json``'s ``seeds``: an integer written as a string ("0", "-1")."""
    if isinstance(key, bool) or not (isinstance(key, int) or isinstance(key, str) and key.lstrip("-").isdigit()):
        raise expected("expected an integer seed -> {iteration, svf_diff, goal_rate, checkpoint_sha256, fingerprint}")
    return int(key)


@dataclass(frozen=True)
class Selection:
    """``selected.json``: per seed the iteration to evaluate (not a path: the run folder is given apart)."""

    method: StrictStr
    select_by: StrictStr
    seeds: dict[Annotated[int, BeforeValidator(_seed_key)], SeedChoice]
    best_seed: StrictInt

    def __post_init__(self) -> None:
        if self.select_by not in SELECT_BY:
            raise ValueError(f"key 'select_by': expected one of {list(SELECT_BY)}, got {self.select_by!r}")
        if not self.seeds:
            raise ValueError("key 'seeds': expected at least one seed")
        if self.best_seed not in self.seeds:
            raise ValueError(f"key 'best_seed': {self.best_seed} is not one of the seeds {sorted(self.seeds)}")

    def to_json(self) -> dict:
        return {"method": self.method, "select_by": self.select_by,
                "seeds": {str(k): {"iteration": c.iteration, "svf_diff": c.svf_diff, "goal_rate": c.goal_rate,
                                   "checkpoint_sha256": c.checkpoint_sha256, "fingerprint": c.fingerprint}
                          for k, c in sorted(self.seeds.items())},
                "best_seed": self.best_seed}

    def write(self, path: str | Path) -> None:
        write_json(path, with_json_digest(self.to_json()))   # with its content digest, checked where it is read

    @classmethod
    def read(cls, path: str | Path, method: str | None = None) -> Selection:
        """Read and validate ``selected.json`` (of ``method`` when given); InputError naming the file and key."""
        path = Path(path)
        if not path.is_file():
            hint = f"; run `socialnav select --method {method}` first" if method else ""
            raise InputError(f"{path}: selection not found{hint}")
        from socialnav.stages import rebuild_with, stage_of_selection

        obj = check_json_digest(read_json(path), path, rebuild_with(stage_of_selection(path)))
        selection = validate_json(cls, obj, path)
        if method is not None and selection.method != method:
            raise InputError(f"{path}: selection of method {selection.method!r}, expected {method!r}")
        return selection

    def checkpoints(self, runs: str | Path, seeds: Iterable[int]) -> dict[int, Path]:
        """``{seed: checkpoint}`` for ``seeds`` in the folder of runs ``runs`` (present, CRC-checked); InputError naming
        what is missing. ``socialnav.selection.checked.verified_checkpoints`` also checks they are the ones selected."""
        seeds = list(seeds)
        missing = [s for s in seeds if s not in self.seeds]
        if missing:
            raise InputError(f"selection of {self.method}: no selected iteration for seed(s) {missing} "
                             f"(it lists {sorted(self.seeds)}); rerun `socialnav select`")
        return {s: run_folder(runs, s).existing_checkpoint(self.seeds[s].iteration) for s in seeds}
