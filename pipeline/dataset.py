"""Stage `dataset`: the scenes of one evaluation dataset (params eval.datasets.<name>) in a folder of their own.

Copies ``<scenes>/<scene>.parquet`` and ``.json`` of the dataset's scenes into ``out`` (built
beside it, renamed into place). `evaluate` reads its dataset's folder, so adding a scene to the
registry reruns `parse` but no evaluation of a dataset whose scenes did not change: DVC sees
the same bytes in this stage's output and stops there.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from socialnav.artifacts import ScenesFolder
from socialnav.config import Params
from socialnav.errors import InputError
from socialnav.io import atomic_dir, ensure_writable_dir


def run(params: Params, name: str, scenes: Path, out: Path) -> list[str]:
    params.eval.scenes_of(name)      # an unknown dataset fails here, naming the known ones
    source = ScenesFolder(Path(scenes), fps=params.data.fps)
    names = list(params.eval.datasets[name])
    for scene in names:                 # every file there and readable before anything is written
        for path in (source.parquet(scene), source.metadata_path(scene)):
            if not path.is_file():
                raise InputError(f"{path}: not found (dataset {name!r} needs scene {scene!r}; run `socialnav parse`)")
        source.load(scene)              # a damaged scene fails here, naming its file, not in `evaluate`
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: exists and is not a folder; expected the folder of dataset {name!r} (remove it or "
                         "pick another --out)")
    ensure_writable_dir(out.parent, f"the folder of dataset {name!r}")   # it is built beside out, then renamed
    with atomic_dir(out) as tmp:
        target = ScenesFolder(tmp)
        for scene in names:
            shutil.copyfile(source.parquet(scene), target.parquet(scene))
            shutil.copyfile(source.metadata_path(scene), target.metadata_path(scene))
    print(f"dataset {name}: {', '.join(names)} -> {out}")
    return names
