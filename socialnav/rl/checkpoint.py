"""Run folders on disk: per-iteration checkpoints, the training history, and :func:`load_policy`.

A training run folder (``data/models/<method>/seed_<k>/``) holds:

- ``checkpoints/iter_<k>.pt``: one ``torch.save`` dict per IRL iteration k (written
  atomically). Keys: ``format``, ``iteration``, ``method``, ``seed``, ``feature_set``,
  ``dims`` (``features`` F, ``state`` F + 2), ``hidden`` (``policy``, ``reward``, ``reward_output``),
  ``fingerprint`` (hash of everything that determines the run), ``row`` (this iteration's
  history row), ``policy`` / ``reward`` state dicts (``reward`` None for the RL baseline),
  ``policy_optimizer`` / ``reward_optimizer``, ``a2c`` (queue position and in-flight episodes),
  ``rng`` (numpy bit-generator state and torch generator state). Only tensors, numbers,
  strings, lists and dicts: every file loads with ``torch.load(weights_only=True)``.
- ``history.tsv``: one row per iteration (:data:`HISTORY_COLUMNS`), tab-separated, with a header.
- ``run.json``: method, seed, feature set, dims, params used, timings.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import torch

from socialnav.errors import InputError
from socialnav.io import atomic_path
from socialnav.rl.networks import PolicyNet, RewardNet

FORMAT = 1
CHECKPOINT_DIR = "checkpoints"
HISTORY_FILE = "history.tsv"
HISTORY_COLUMNS = ("iteration", "svf_diff", "mean_return", "goal_rate", "collision_rate", "timeout_rate",
                   "a2c_policy_loss", "a2c_value_loss", "a2c_entropy", "wall_s")
_ITER_RE = re.compile(r"^iter_(\d+)\.pt$")


def checkpoint_path(run_dir: str | Path, iteration: int) -> Path:
    return Path(run_dir) / CHECKPOINT_DIR / f"iter_{iteration}.pt"


def list_checkpoints(run_dir: str | Path) -> dict[int, Path]:
    """``{iteration: path}`` of the checkpoints in a run folder, by iteration."""
    folder = Path(run_dir) / CHECKPOINT_DIR
    if not folder.is_dir():
        return {}
    found = {int(m.group(1)): p for p in folder.iterdir() if (m := _ITER_RE.match(p.name))}
    return dict(sorted(found.items()))


def save_checkpoint(path: str | Path, checkpoint: dict) -> None:
    """Write a checkpoint dict atomically (temporary file + rename)."""
    with atomic_path(path) as tmp:
        torch.save(checkpoint, tmp)


def load_checkpoint(path: str | Path) -> dict:
    """Read a checkpoint written by :func:`save_checkpoint` (weights only: no code is unpickled)."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: checkpoint not found (run `socialnav train`)")
    try:
        ck = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - any unreadable file is the same input error
        raise InputError(f"{path}: not a readable checkpoint ({e})") from None
    if not isinstance(ck, dict) or ck.get("format") != FORMAT:
        raise InputError(f"{path}: not a socialnav checkpoint of format {FORMAT}")
    return ck


def load_policy(path: str | Path) -> tuple[PolicyNet, RewardNet | None, dict]:
    """The policy (eval mode, CPU), the reward net (None for the RL baseline) and metadata of a checkpoint.

    ``meta``: ``feature_set`` (str), ``dims`` (``{"features": F, "state": F + 2}``), ``hidden``
    (``{"policy": h, "reward": h | None}``), ``method``, ``seed``, ``iteration``, ``svf_diff``.
    The policy takes ``features [N, F]`` float (the feature set's uint8 output cast to float).
    """
    ck = load_checkpoint(path)
    dims, hidden = ck["dims"], ck["hidden"]
    policy = PolicyNet(int(dims["features"]), int(hidden["policy"]))
    policy.load_state_dict(ck["policy"])
    policy.eval()
    reward = None
    if ck.get("reward") is not None:
        reward = RewardNet(int(dims["state"]), int(hidden["reward"]), output=hidden.get("reward_output", "tanh"))
        reward.load_state_dict(ck["reward"])
        reward.eval()
    meta = {
        "feature_set": ck["feature_set"], "dims": dict(dims), "hidden": dict(hidden), "method": ck["method"],
        "seed": ck["seed"], "iteration": ck["iteration"], "svf_diff": ck["row"]["svf_diff"],
    }
    return policy, reward, meta


# ---------------------------------------------------------------------------- history
def _fmt(value: object) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return str(value)


def write_history(path: str | Path, rows: list[dict]) -> None:
    """Write ``history.tsv`` atomically (floats in full precision, ``repr``)."""
    lines = ["\t".join(HISTORY_COLUMNS)]
    lines += ["\t".join(_fmt(row[c]) for c in HISTORY_COLUMNS) for row in rows]
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n")


def read_history(path: str | Path) -> list[dict]:
    """Rows of a ``history.tsv``: ``iteration`` int, every other column float. InputError naming the file if bad."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: training history not found (run `socialnav train`)")
    lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
    if not lines:
        raise InputError(f"{path}: empty history (expected a header {list(HISTORY_COLUMNS)})")
    header = lines[0].split("\t")
    missing = [c for c in HISTORY_COLUMNS if c not in header]
    if missing:
        raise InputError(f"{path}: header lacks column(s) {missing}; expected {list(HISTORY_COLUMNS)}")
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        cells = line.split("\t")
        if len(cells) != len(header):
            raise InputError(f"{path}:{n}: expected {len(header)} tab-separated values, got {len(cells)}")
        try:
            row = {c: float(v) for c, v in zip(header, cells)}
            row["iteration"] = int(cells[header.index("iteration")])
        except ValueError as e:
            raise InputError(f"{path}:{n}: {e}") from None
        rows.append(row)
    return rows
