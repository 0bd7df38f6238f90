"""The recordings of many episodes into one folder (``<recordings>/<method>/<dataset>``), atomically,
in a writer process beside the evaluation: one .rrd per episode (:mod:`socialnav.viz.episode`) and the
folder's ``index.parquet`` (:func:`socialnav.artifacts.build_recordings_index`).

The writer process is forked with its state (the scenes, an :class:`~socialnav.viz.episode.EpisodeWriter`)
in this module's globals (:data:`_CHILD`): a forked process inherits them instead of being sent them.
"""

from __future__ import annotations

import multiprocessing
import os
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from pathlib import Path

import pandas as pd

from socialnav.artifacts import EPISODE_KEYS, RecordingsFolder, build_recordings_index
from socialnav.config import EnvConfig, FeaturesConfig
from socialnav.data.scene import Scene
from socialnav.eval.trace import EpisodeTrace
from socialnav.io import atomic_dir, end_with_parent, ignore_sigint, sigint_blocked
from socialnav.viz.episode import EpisodeWriter, index_row, recording_name

WRITER_PROCESSES = 1              # episode files are written by 1 process beside the evaluation (RecordingsWriter)
WRITER_NICE = 10                  # ... at a lower priority: it has until the end of the stage, the evaluation has not


def _metrics_rows(traces: list[EpisodeTrace], episodes: pd.DataFrame | None) -> list[dict | None]:
    """Each trace's row of ``episodes`` as a dict (None where it has none)."""
    if episodes is None or not len(episodes) or not set(EPISODE_KEYS) <= set(episodes.columns):
        return [None] * len(traces)
    by_key = {tuple(r[k] for k in EPISODE_KEYS): r for r in episodes.to_dict("records")}
    return [by_key.get((t.method, t.dataset, t.seed, t.scene, t.ped_id)) for t in traces]


# The writer process's state (set by _start_writer in the child).
_CHILD: dict = {}


def _start_writer(scenes: dict[str, Scene], env: EnvConfig, features: FeaturesConfig, nice: int = 0) -> None:
    if multiprocessing.parent_process() is not None:
        # A worker: Ctrl-C reaches the whole process group, but the evaluation (the parent) handles it, stops
        # this process when its batch is written, and prints the one line; a worker never prints a traceback.
        # It was forked with SIGINT blocked (submit), so none arrived before this. It ends when the evaluation
        # ends, however that ends (a kill -9 of the evaluation leaves no writer behind).
        end_with_parent()
        ignore_sigint()
    if nice:
        os.nice(nice)      # the writer process: the evaluation comes first when the cores are busy
    _CHILD.update(writer=EpisodeWriter(env, features), scenes=scenes)


def _write_batch(folder: Path, items: list[tuple[EpisodeTrace, str, dict | None]]) -> list[dict]:
    """Write ``(trace, file name, metrics)`` items into ``folder``; their index rows (with ``bytes``)."""
    writer, scenes = _CHILD["writer"], _CHILD["scenes"]
    rows = []
    for trace, name, metrics in items:
        size = writer.write(folder / name, scenes[trace.scene], trace, metrics, atomic=False)
        rows.append({**index_row(trace, name), "bytes": size})
    return rows


def _stop_writer() -> None:
    writer = _CHILD.pop("writer", None)
    if writer is not None:
        writer.close()


class RecordingsWriter:
    """Writes the recordings of many episodes into one folder, atomically, in a writer process.

    ``submit`` episodes as they are evaluated: the caller goes on evaluating while they are written,
    so on a spare core recording costs the evaluation almost nothing (threads would not do: half the
    work is Python, and they would share the evaluation's GIL). ``finish`` with the episodes table
    writes ``index.parquet``. The folder is built beside ``out_dir`` and renamed into place when the
    ``with`` block ends without an error, so a failure leaves ``out_dir`` as it was.

    The writer process is forked when the first batch comes (scenes and the writer's state are
    inherited, not sent; each batch's traces are pickled to it). ``processes=0`` writes in the
    calling process instead (the default on a single core).

    Args:
        out_dir: the recordings folder (``<recordings>/<method>/<dataset>``).
        scenes: every scene a submitted trace may come from, by name.
        env, features: the params sections :class:`EpisodeWriter` reads.
        processes: writer processes (0: none).
    """

    def __init__(self, out_dir: Path, scenes: dict[str, Scene], env: EnvConfig, features: FeaturesConfig,
                 processes: int | None = None) -> None:
        self.out_dir = Path(out_dir)
        self.scenes = scenes
        self.env, self.features = env, features
        self.processes = (WRITER_PROCESSES if (os.cpu_count() or 1) > 1 else 0) if processes is None else processes
        self._names: set[str] = set()
        self._batches: list = []
        self.index: pd.DataFrame | None = None

    def __enter__(self) -> RecordingsWriter:
        self._stack = ExitStack()
        self.tmp = self._stack.enter_context(atomic_dir(self.out_dir))
        if self.processes:
            self._pool = ProcessPoolExecutor(self.processes, mp_context=multiprocessing.get_context("fork"),
                                             initializer=_start_writer,
                                             initargs=(self.scenes, self.env, self.features, WRITER_NICE))
        else:
            _start_writer(self.scenes, self.env, self.features)
        return self

    def __exit__(self, kind, value, tb) -> None:
        try:
            self._close(failed=kind is not None)
            if kind is None and self.index is None:
                raise RuntimeError("RecordingsWriter: finish() was not called: no index")
        except BaseException as e:
            if kind is None:
                kind, value, tb = type(e), e, e.__traceback__
            self._stack.__exit__(kind, value, tb)     # removes the temporary folder
            raise
        self._stack.__exit__(kind, value, tb)

    def _close(self, failed: bool) -> None:
        if not self.processes:
            _stop_writer()
            return
        try:
            if not failed:
                self._pool.submit(_stop_writer).result()
        finally:
            if failed:
                # A failure or an interrupt drops the batch in progress instead of waiting for it: the writer runs
                # at a lower priority, so on a busy machine its batch could take minutes. Ended first, it writes
                # nothing into the temporary folder once that is removed. (The executor has no public terminate
                # before Python 3.14.)
                for process in list((getattr(self._pool, "_processes", None) or {}).values()):
                    process.terminate()
            # Waits for the writer to end (a batch in progress, when nothing failed).
            self._pool.shutdown(wait=True, cancel_futures=failed)

    def submit(self, traces: list[EpisodeTrace], episodes: pd.DataFrame | None = None) -> None:
        """Queue ``traces`` (``episodes``: their rows of the episodes table, for the events log)."""
        names = [recording_name(t) for t in traces]
        dup = sorted({n for n, k in Counter(names).items() if k > 1} | (set(names) & self._names))
        if dup:
            raise ValueError(f"two traces map to the same recording: {dup[:3]}")
        missing = sorted({t.scene for t in traces} - set(self.scenes))
        if missing:
            raise ValueError(f"no scene given for {missing}")
        self._names.update(names)
        items = list(zip(traces, names, _metrics_rows(traces, episodes)))
        if self.processes:
            with sigint_blocked():        # the first submit forks the writer: it starts with SIGINT blocked
                self._batches.append(self._pool.submit(_write_batch, self.tmp, items))
        else:
            self._batches.append(_write_batch(self.tmp, items))

    def finish(self, episodes: pd.DataFrame | None) -> pd.DataFrame:
        """Wait for every file, then write and return the index (joined with ``episodes``)."""
        rows = [row for b in self._batches for row in (b.result() if self.processes else b)]
        self.index = build_recordings_index(rows, episodes)
        RecordingsFolder(self.tmp).write_index(self.index)
        return self.index


def write_recordings(out_dir: Path, traces: list[EpisodeTrace], scenes: dict[str, Scene],
                     episodes: pd.DataFrame | None, env: EnvConfig, features: FeaturesConfig) -> pd.DataFrame:
    """One .rrd per trace in ``out_dir`` plus ``out_dir/index.parquet``; returns the index.

    ``env`` and ``features`` are the params sections :class:`EpisodeWriter` reads. Atomic: see
    :class:`RecordingsWriter`.
    """
    with RecordingsWriter(out_dir, scenes, env, features) as writer:
        writer.submit(traces, episodes)
        return writer.finish(episodes)
