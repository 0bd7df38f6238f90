"""Checkpoint files: :func:`save_checkpoint`, :func:`load_checkpoint` and :func:`load_policy`.

Where they live is :class:`socialnav.artifacts.RunFolder`'s business
(``<models>/<method>/seeds/seed_<k>/checkpoints/iter_<i>.pt``). A checkpoint is one
``torch.save`` dict per IRL iteration, written atomically. Keys: ``format``, ``iteration``,
``method``, ``seed``, ``feature_set``, ``dims`` (``features`` F, ``state`` F + 2), ``hidden``
(``policy``, ``reward``, ``reward_output``), ``fingerprint`` (hash of everything that
determines the run), ``row`` (this iteration's history row), ``policy`` / ``reward`` state
dicts (``reward`` None for the RL baseline), ``policy_optimizer`` / ``reward_optimizer``,
``solver`` (the policy solver's queue position and in-flight episodes; ``a2c`` in format 1),
``rng`` (numpy bit-generator state and torch generator state). Only tensors, numbers, strings, lists
and dicts: every file loads with ``torch.load(weights_only=True)``.

Identical runs give byte-identical files: the dict holds no timings, and it is serialised in
memory (torch names the zip's folder after the file it writes to; a buffer gets the fixed name
``archive``, not the random temporary name). Every read checks the zip's CRC-32 of every member
first (:func:`verify_checkpoint`), so a damaged file is refused, never loaded as NaN weights.
"""

from __future__ import annotations

import hashlib
import io
from pathlib import Path

import torch

from socialnav.artifacts import CHECKPOINT_REMEDY, CheckpointMeta
from socialnav.errors import InputError
from socialnav.io import atomic_path, read_verified_zip
from socialnav.rl.networks import PolicyNet, RewardNet

FORMAT = 2   # 2: the solver's state is under "solver" (1 called it "a2c", though it also held PPO's)


class CheckpointFormatError(InputError):
    """A socialnav checkpoint of another format: never loaded (`train` discards a run's and starts it afresh)."""


class NewerCheckpointError(InputError):
    """A checkpoint a newer socialnav wrote: refused, never discarded (it may be another version's finished run)."""


def save_checkpoint(path: str | Path, checkpoint: dict) -> None:
    """Write a checkpoint dict atomically (temporary file + rename); same dict, same bytes."""
    buf = io.BytesIO()
    torch.save(checkpoint, buf)
    with atomic_path(path) as tmp:
        tmp.write_bytes(buf.getvalue())


def verify_checkpoint(path: str | Path) -> bytes:
    """The file's bytes, after checking it is a zip whose every member matches its CRC-32; InputError otherwise."""
    return read_verified_zip(path, "checkpoint", CHECKPOINT_REMEDY)


def load_checkpoint(path: str | Path) -> dict:
    """Read a checkpoint written by :func:`save_checkpoint`: CRC-checked, weights only (no code is unpickled)."""
    return read_checkpoint(path)[0]


def read_checkpoint(path: str | Path) -> tuple[dict, str]:
    """:func:`load_checkpoint`'s dict and the sha256 of the file's bytes (what ``selected.json`` records)."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: checkpoint not found (run `socialnav train`)")
    data = verify_checkpoint(path)
    try:
        ck = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - any unreadable file is the same input error
        raise InputError(f"{path}: not a readable checkpoint ({' '.join(str(e).split())[:200]})") from None
    if not isinstance(ck, dict) or "format" not in ck:
        raise InputError(f"{path}: not a socialnav checkpoint (no format key)")
    if isinstance(ck["format"], int) and not isinstance(ck["format"], bool) and ck["format"] > FORMAT:
        raise NewerCheckpointError(
            f"{path}: written by a newer socialnav (checkpoint format {ck['format']}; this one reads format {FORMAT}): "
            f"upgrade socialnav, or retrain with this one (remove {path.parent}, then `socialnav train` or "
            "`dvc repro`)")
    if ck["format"] != FORMAT:
        raise CheckpointFormatError(
            f"{path}: a checkpoint of format {ck['format']!r}, this code reads format {FORMAT} (the solver's state "
            "moved from 'a2c' to 'solver'); rerun `socialnav train` for this run, which starts it afresh "
            "(`dvc repro` does so)")
    CheckpointMeta.of(ck, path)   # the run's keys and its history row: a damaged one fails here, naming the key
    return ck, hashlib.sha256(data).hexdigest()


def _shown(value: object) -> str:
    return repr(value[:40]) if isinstance(value, str) else str(value)[:40]


def check_identity(path: str | Path, ck: dict, **expected: object) -> None:
    """InputError naming ``path`` unless the checkpoint's stored ``method``, ``seed``, ``iteration``, ``fingerprint``
    (those given) are the expected ones: the path, ``run.json`` and ``selected.json`` say which it must be."""
    for key, want in expected.items():
        got = ck.get(key)
        if got != want or isinstance(got, bool) != isinstance(want, bool):
            raise InputError(f"{path}: a checkpoint of {key} {_shown(got)}, expected {_shown(want)} (from its "
                             "path, run.json or selected.json): copied from another run? rerun `socialnav train` "
                             "for this run")
    row = ck.get("row")
    if not isinstance(row, dict) or ("iteration" in expected and row.get("iteration") != expected["iteration"]):
        raise InputError(f"{path}: its history row is missing or of another iteration; rerun `socialnav train`")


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
