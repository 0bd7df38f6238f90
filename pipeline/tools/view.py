"""Command `view`: open one pedestrian's evaluated episodes in the Rerun viewer (not a stage).

Finds in the recordings indexes (``<recordings>/<method>/<dataset>/index.parquet``) the episodes in
which an agent replaced pedestrian ``ped`` of ``dataset`` — of every evaluated method unless
``methods`` names some, of every seed unless ``seed`` is given (baselines have seed 0 only) — and
opens, in one viewer bound to 127.0.0.1 with Rerun's usage analytics off: a layout file written for
them (in a temporary folder of this run's own, removed however the command ends: the viewer closed, an
error, Ctrl-C, SIGTERM or SIGHUP; with ``--print`` it goes to ``$XDG_CACHE_HOME/socialnav/view/``, mode 0700,
one file per pedestrian replaced on the next run, since the printed command opens it later), the scene layer
(``<recordings>/scenes/<dataset>/<scene>.rrd``) and the episode files, each checked first with
``rerun rrd verify``; an index that names a file outside its folder is refused. They share the scene's
recording id, so the viewer pools them: the methods overlaid on the same episode, in its crowd
(``socialnav.viz.view`` says how rerun 0.41 does it).
"""

from __future__ import annotations

import os
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import pandas as pd

from socialnav.artifacts import recordings_folder, scene_layer_path
from socialnav.config import METHODS, Params
from socialnav.errors import InputError
from socialnav.methods import SCHEDULED_FORM, is_learned, is_method, method_order

MARGIN = 2.0      # m around the episodes' paths in the first view of the scene


def new_layout_dir() -> Path:
    """A folder of this run's own for the layout file (mode 0700; not shared between users or runs)."""
    return Path(tempfile.mkdtemp(prefix="socialnav-view-"))


def kept_layout_dir() -> Path:
    """Where ``--print`` keeps its layout file for the command it prints: ``$XDG_CACHE_HOME/socialnav/view``
    (default ``~/.cache``), this user's own (mode 0700); the same pedestrian's file is replaced, so they do not
    pile up like temporary folders would."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "socialnav" / "view"
    base.mkdir(parents=True, exist_ok=True, mode=0o700)
    os.chmod(base, 0o700)
    return base


class _Ended(BaseException):
    """SIGTERM or SIGHUP while the viewer runs: unwinds to the ``finally`` that removes the temporary folder."""


def _on_end(signum: int, frame: object) -> None:
    raise _Ended(signum)


def find_episodes(recordings: Path, dataset: str, ped: int, methods: list[str] | None = None,
                  seed: int | None = None, scene: str | None = None) -> pd.DataFrame:
    """The index rows (with ``path``) of the recorded episodes of pedestrian ``ped`` of ``dataset``.

    Raises InputError when there are none, naming what was looked for, or when the pedestrian id is
    in several scenes of the dataset and ``scene`` does not say which.
    """
    unknown = sorted(m for m in methods or [] if not is_method(m))
    if unknown:
        raise InputError(f"unknown method(s) {unknown}; expected some of {list(METHODS)} or {SCHEDULED_FORM}")
    frames = []
    for method in methods or _indexed_methods(recordings, dataset):
        idx = recordings_folder(recordings, method, dataset).read_index()
        if idx is not None and len(idx):
            frames.append(idx.assign(method=method, dataset=dataset))
    if not frames:
        raise InputError(f"no recordings index under {Path(recordings)}/<method>/{dataset}/index.parquet for "
                         f"{methods or 'any method'} (run the evaluate stages with record.episodes: all)")
    rows = pd.concat(frames, ignore_index=True)
    rows = rows[rows["ped_id"] == ped]
    if scene is not None:
        rows = rows[rows["scene"] == scene]
    if seed is not None:     # learned methods: that seed; a baseline has seed 0 only and always shows
        rows = rows[(rows["seed"] == seed) | ~rows["method"].isin(_learned(rows))]
    if rows.empty:
        what = f"pedestrian {ped}" + (f" of scene {scene}" if scene else "") + (f", seed {seed}" if seed is not None
                                                                                 else "")
        raise InputError(f"no recorded episode of {what} in dataset {dataset!r} ({methods or 'any method'})")
    scenes = sorted(rows["scene"].unique())
    if len(scenes) > 1:
        raise InputError(f"pedestrian {ped} is in several scenes of {dataset!r} ({scenes}): choose one with --scene")
    return rows.sort_values(["method", "seed"], key=lambda c: c.map(method_order) if c.name == "method" else c,
                            kind="stable").reset_index(drop=True)


def _indexed_methods(recordings: Path, dataset: str) -> list[str]:
    """Every method with a recordings folder for ``dataset`` (the scheduled baselines included)."""
    root = Path(recordings)
    names = [p.name for p in root.iterdir() if (p / dataset).is_dir() and is_method(p.name)] if root.is_dir() else []
    return sorted(names, key=method_order)


def _learned(rows: pd.DataFrame) -> list[str]:
    return [m for m in rows["method"].unique() if is_learned(m)]


def _span(rows: pd.DataFrame) -> tuple[int, int] | None:
    if not {"first_frame", "last_frame"} <= set(rows.columns):
        return None
    return int(rows["first_frame"].min()), int(rows["last_frame"].max())


def _bounds(rows: pd.DataFrame) -> tuple[float, float, float, float] | None:
    if not {"x_min", "y_min", "x_max", "y_max"} <= set(rows.columns):
        return None
    return (float(rows["x_min"].min()) - MARGIN, float(rows["y_min"].min()) - MARGIN,
            float(rows["x_max"].max()) + MARGIN, float(rows["y_max"].max()) + MARGIN)


def _panels(rows: pd.DataFrame) -> list[str]:
    from socialnav.viz.layout import PANELS

    drop = {p for p, col in (("action", "has_actions"), ("reward", "has_reward"))
            if col in rows.columns and not rows[col].astype(bool).any()}
    return [p for p in PANELS if p not in drop]


def prepare(recordings: Path, dataset: str, ped: int, methods: list[str] | None = None, seed: int | None = None,
            scene: str | None = None, layout_dir: Path | None = None) -> tuple[list[Path], pd.DataFrame]:
    """The files to open, in order (layout file, scene layer if present, episodes), and the episodes' rows."""
    from socialnav.viz.view import write_layout

    rows = find_episodes(Path(recordings), dataset, ped, methods, seed, scene)
    scene_name = str(rows["scene"].iloc[0])
    missing = [str(p) for p in rows["path"] if not Path(p).is_file()]
    if missing:
        raise InputError(f"recordings listed in the index are missing: {missing[:3]}")
    episodes = [Path(p) for p in rows["path"]]
    layer = scene_layer_path(recordings, dataset, scene_name)
    if not layer.is_file():
        print(f"note: no scene layer {layer} (run `socialnav record --scene-layer`): the episodes without their "
              "crowd", file=sys.stderr)
    verify_recordings(([layer] if layer.is_file() else []) + episodes)     # nothing damaged reaches the viewer
    agents = [(str(r.method), int(r.seed), int(r.ped_id)) for r in rows.itertuples()]
    layout = write_layout((layout_dir or new_layout_dir()) / f"{dataset}__{scene_name}__ped{ped}.rrd",
                          scene_name, agents, _span(rows), _bounds(rows), _panels(rows))
    return [layout] + ([layer] if layer.is_file() else []) + episodes, rows


def verify_recordings(files: list[Path]) -> None:
    """InputError naming the first of ``files`` that ``rerun rrd verify`` refuses (one call when all are good)."""
    from socialnav.viz.rrd import verify

    if not files or verify(files) is None:
        return
    for f in files:
        problem = verify([f])
        if problem is not None:
            raise InputError(f"{f}: not a valid Rerun recording ({problem[:300]}); rerun the stage that wrote it "
                             "(`socialnav evaluate`, or `socialnav record --scene-layer` for a scene layer)")


def run(params: Params, dataset: str, ped: int, methods: list[str] | None, seed: int | None, scene: str | None,
        recordings: Path, print_only: bool = False, screenshot: Path | None = None, frame: int | None = None,
        layout_dir: Path | None = None) -> int:
    """Open the viewer (or, ``print_only``, print its command; ``screenshot``, save a headless PNG); its exit code."""
    from socialnav.viz.rrd import rerun_env
    from socialnav.viz.view import screenshot as take_screenshot
    from socialnav.viz.view import viewer_command

    params.eval.scenes_of(dataset)   # an unknown dataset fails here, naming the known ones
    own = layout_dir is None and not print_only       # a folder of this run's own, removed when the command ends
    folder = layout_dir if layout_dir is not None else kept_layout_dir() if print_only else new_layout_dir()
    handled = (signal.SIGTERM, signal.SIGHUP) if own and threading.current_thread() is threading.main_thread() else ()
    previous = {sig: signal.signal(sig, _on_end) for sig in handled}
    try:
        files, rows = prepare(recordings, dataset, ped, methods, seed, scene, folder)
        cmd = viewer_command(files)
        shown = ", ".join(f"{r.method} seed {r.seed}" for r in rows.itertuples())
        if screenshot is not None:
            span = _span(rows)
            at = frame if frame is not None else (0 if span is None else (span[0] + span[1]) // 2)
            take_screenshot(files, Path(screenshot), at)
            print(f"{screenshot}: pedestrian {ped} of {rows['scene'].iloc[0]} at frame {at}: {shown}")
            return 0
        # What the project runs: analytics off (CI=1, socialnav.viz.rrd.rerun_env), bound to 127.0.0.1.
        print("CI=1 " + shlex.join(cmd))
        if print_only:
            return 0
        print(f"pedestrian {ped} of {rows['scene'].iloc[0]}: {shown}", file=sys.stderr)
        return subprocess.call(cmd, env=rerun_env())
    except _Ended as e:
        return 128 + e.args[0]           # the shell's code for a command ended by that signal
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if own:
            shutil.rmtree(folder, ignore_errors=True)
