"""Command `scenes`: the scene registry (params.data.scenes) with what `parse` found in each scene.

One row per registered scene: format, source (file or URL), whether its sha256 is pinned, whether
it is parsed (``<scenes>/<scene>.json``) and, if so, pedestrians, lengths, annotation rate, the
pedestrians dropped, the tracks split at long gaps and the implausibly fast pedestrians, and the
roles params give it (training, features, evaluation datasets).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from socialnav.artifacts import ScenesFolder
from socialnav.config import Params


def table(params: Params, scenes: Path) -> pd.DataFrame:
    folder = ScenesFolder(Path(scenes))
    rows = []
    for name, src in params.data.scenes.items():
        meta = folder.metadata(name)
        roles = (["train"] if name in params.train.scenes else []) + (
            ["features"] if name in params.features.scenes else []) + [
            f"eval:{d}" for d, names in params.eval.datasets.items() if name in names]
        lengths = (meta or {}).get("length_frames") or {}
        rate = (meta or {}).get("annotation_hz")
        rows.append({
            "scene": name, "format": src.format, "source": src.file or src.url,
            "pinned": src.sha256 is not None, "parsed": meta is not None,
            "pedestrians": (meta or {}).get("n_pedestrians"),
            "length_frames": f"{lengths['min']}–{lengths['max']} (mean {lengths['mean']:.0f})" if lengths else "",
            "annotation": (f"{rate:g} Hz" if rate else "splines" if src.format == "vsp" else "") if meta else "",
            # Messy data (<scene>.json): pedestrians dropped (too few rows / control points), tracks split at
            # gaps longer than data.max_gap_s, pedestrians faster than data.max_speed (kept, reported).
            "dropped": (meta or {}).get("n_dropped"),
            "split": (meta or {}).get("n_split"),
            "fast": (meta or {}).get("n_fast"),
            "roles": ", ".join(roles),
        })
    return pd.DataFrame(rows)


def run(params: Params, scenes: Path) -> pd.DataFrame:
    out = table(params, scenes)
    with pd.option_context("display.max_colwidth", 60, "display.width", 200):
        print(out.to_string(index=False))
    missing = out.loc[~out["parsed"], "scene"].tolist()
    if missing:
        print(f"\nnot parsed yet: {missing} (run `dvc repro parse` or `socialnav fetch && socialnav parse`)")
    return out
