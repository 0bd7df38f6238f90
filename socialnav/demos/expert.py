"""Expert demonstrations on disk: ``data/features/<feature_set>/<scene>.npz`` (written by `socialnav features`).

Arrays in the file:
- ``states [N, F + 2]`` uint8: the counted states of every pedestrian's ground-truth episode
  (features + ``at_goal``/``collided`` bits), concatenated in pedestrian order;
- ``weights [N]``: 1 per visited state, H_p − t for the absorbing terminal state;
- ``t [N]``: step index; ``offsets [P + 1]``: pedestrian j's rows are ``offsets[j]:offsets[j+1]``;
- ``ped_ids [P]``, ``cols [P]`` (scene columns), ``horizon [P]`` H_p, ``reason [P]``, ``steps [P]``;
- ``svf_states [S, F + 2]`` uint8 and ``svf_mass [S]``: the expert SVF over all P pedestrians;
- ``feature_set`` (str), ``dim`` (F), ``scene`` (str).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import cast

import numpy as np

from socialnav.config import EnvConfig, FeaturesConfig
from socialnav.data.scene import Scene
from socialnav.demos.svf import SVF, StateTrajectories, collect_states
from socialnav.env.replay import EnvParams, horizons
from socialnav.errors import InputError
from socialnav.features.core import make_feature_set
from socialnav.io import read_npz, write_npz

REQUIRED = ("states", "weights", "t", "offsets", "ped_ids", "cols", "horizon", "reason", "steps", "svf_states",
            "svf_mass", "feature_set", "dim", "scene")


@dataclass(frozen=True)
class ExpertData:
    """The demonstrations of P pedestrians of one scene in one feature set (F = ``dim`` features).

    ``ped_ids [P]`` and ``cols [P]`` (scene columns) name the pedestrians; ``trajectories`` holds
    their P counted episodes (states ``[N, F + 2]``) and ``svf`` the expert SVF over them.
    """

    scene: str
    feature_set: str
    dim: int
    ped_ids: np.ndarray
    cols: np.ndarray
    trajectories: StateTrajectories
    svf: SVF
    scene_sha256: str | None = None   # digest of the <scene>.parquet the demonstrations come from

    def __post_init__(self) -> None:
        if not self.dim >= 1:
            raise ValueError(f"ExpertData.dim: expected >= 1 features, got {self.dim!r}")
        P = self.trajectories.horizon.shape[0]
        for name in ("ped_ids", "cols"):
            value = getattr(self, name)
            if not isinstance(value, np.ndarray) or value.shape != (P,) or value.dtype.kind not in "iu":
                got = f"{value.shape} {value.dtype}" if isinstance(value, np.ndarray) else type(value).__name__
                raise ValueError(f"ExpertData.{name}: expected integer shape ({P},) (one per episode), got {got}")
        D = self.dim + 2
        if self.trajectories.states.shape[1] != D:
            raise ValueError(f"ExpertData.trajectories: expected states [N, {D}] (dim {self.dim} + 2 terminal bits), "
                             f"got {self.trajectories.states.shape}")
        if self.svf.dim != D:
            raise ValueError(f"ExpertData.svf: expected states [S, {D}] (dim {self.dim} + 2 terminal bits), "
                             f"got {self.svf.states.shape}")

    def first(self, n: int | None) -> ExpertData:
        """The first ``n`` pedestrians only, with their SVF renormalised by their own Σ H_p (tiny runs)."""
        if n is None or n >= self.ped_ids.size:
            return self
        tr = self.trajectories
        end = int(tr.offsets[n])
        sub = StateTrajectories(states=tr.states[:end], weights=tr.weights[:end], episode=tr.episode[:end],
                                t=tr.t[:end], offsets=tr.offsets[: n + 1], horizon=tr.horizon[:n],
                                reason=tr.reason[:n], steps=tr.steps[:n],
                                actions=None if tr.actions is None else tr.actions[:end])
        return ExpertData(scene=self.scene, feature_set=self.feature_set, dim=self.dim, ped_ids=self.ped_ids[:n],
                          cols=self.cols[:n], trajectories=sub, svf=sub.svf(), scene_sha256=self.scene_sha256)


    def only(self, keep: np.ndarray) -> ExpertData:
        """The pedestrians where ``keep [P]`` (bool) is set, in their order, with their SVF renormalised by their own
        Σ H_p (``train.demonstrations: no_contact``)."""
        keep = np.asarray(keep, bool)
        tr = self.trajectories
        if keep.shape != tr.horizon.shape:
            raise ValueError(f"ExpertData.only: expected one flag per pedestrian {tr.horizon.shape}, got {keep.shape}")
        rows = keep[tr.episode]
        new_index = np.cumsum(keep) - 1
        offsets = np.concatenate([[0], np.cumsum(np.diff(tr.offsets)[keep])]).astype(tr.offsets.dtype)
        sub = StateTrajectories(states=tr.states[rows], weights=tr.weights[rows], episode=new_index[tr.episode[rows]],
                                t=tr.t[rows], offsets=offsets,
                                horizon=tr.horizon[keep], reason=tr.reason[keep], steps=tr.steps[keep],
                                actions=None if tr.actions is None else tr.actions[rows])
        return ExpertData(scene=self.scene, feature_set=self.feature_set, dim=self.dim, ped_ids=self.ped_ids[keep],
                          cols=self.cols[keep], trajectories=sub, svf=sub.svf(), scene_sha256=self.scene_sha256)


def pool(experts: list[ExpertData], scene: str, col_offsets: np.ndarray, id_offsets: np.ndarray) -> ExpertData:
    """The demonstrations of several scenes as those of their pooled scene (``Scene.concat``'s offsets).

    Episodes are concatenated in scene order; the SVF is recounted over all of them, so every
    pedestrian weighs the same whatever scene it comes from.
    """
    if len({(e.feature_set, e.dim) for e in experts}) != 1:
        raise ValueError(f"pool: experts of different feature sets {[(e.feature_set, e.dim) for e in experts]}")
    trs = [e.trajectories for e in experts]
    starts = np.cumsum([0] + [int(t.offsets[-1]) for t in trs[:-1]])
    n_eps = np.cumsum([0] + [t.horizon.size for t in trs[:-1]])
    tr = StateTrajectories(
        states=np.concatenate([t.states for t in trs]), weights=np.concatenate([t.weights for t in trs]),
        episode=np.concatenate([t.episode + n for t, n in zip(trs, n_eps)]),
        t=np.concatenate([t.t for t in trs]),
        offsets=np.concatenate([[0]] + [t.offsets[1:] + s for t, s in zip(trs, starts)]).astype(trs[0].offsets.dtype),
        horizon=np.concatenate([t.horizon for t in trs]), reason=np.concatenate([t.reason for t in trs]),
        steps=np.concatenate([t.steps for t in trs]),
        actions=None if any(t.actions is None for t in trs) else np.concatenate([t.actions for t in trs]))
    e0 = experts[0]
    return ExpertData(scene=scene, feature_set=e0.feature_set, dim=e0.dim,
                      ped_ids=np.concatenate([e.ped_ids + o for e, o in zip(experts, id_offsets)]),
                      cols=np.concatenate([e.cols + o for e, o in zip(experts, col_offsets)]),
                      trajectories=tr, svf=tr.svf())


def training_gaps(scenes: list[Scene], horizon_factor: float) -> list[int]:
    """The empty frames after each scene but the last when they are pooled: enough that no episode, run to its
    horizon H_p, reaches the next scene's frames."""
    gaps = []
    for sc in scenes[:-1]:
        end = int((sc.first + horizons(sc, np.arange(sc.n_peds), horizon_factor)).max())
        gaps.append(max(0, end - sc.n_frames + 1) + 1)
    return gaps


def training_set(scenes: list[Scene], experts: list[ExpertData], horizon_factor: float) -> tuple[Scene, ExpertData]:
    """The scene and demonstrations to train on: one scene as it is, several pooled (``train.scenes``).

    Pooled scenes are put back to back (``Scene.concat``) with enough empty frames between them
    that no episode, run to its horizon H_p, reaches the next scene's frames.
    """
    if len(scenes) != len(experts) or not scenes:
        raise ValueError(f"training_set: {len(scenes)} scenes and {len(experts)} experts")
    if len(scenes) == 1:
        return scenes[0], experts[0]
    pooled, col_off, id_off = Scene.concat(scenes, "+".join(s.name for s in scenes),
                                           training_gaps(scenes, horizon_factor))
    return pooled, pool(experts, pooled.name, col_off, id_off)


def expert_demonstrations(scene: Scene, feature_set: str, env: EnvConfig, features: FeaturesConfig) -> ExpertData:
    """The demonstrations of every pedestrian of ``scene`` in ``feature_set``: each ground-truth episode replayed
    through the feature extractor, counted with absorbing padding to H_p (docs/method.md §4), and their SVF.

    The one computation of the `features` stage (which saves it), ``socialnav ablate`` (whose variants may change
    what it depends on) and ``socialnav bench``.
    """
    params = EnvParams.from_config(env, fps=scene.fps)
    fs = make_feature_set(feature_set, features, params)
    cols = np.arange(scene.n_peds)
    tr = collect_states(scene, cols, params, fs)
    return ExpertData(scene=scene.name, feature_set=feature_set, dim=fs.dim, ped_ids=scene.ped_ids[cols], cols=cols,
                      trajectories=tr, svf=tr.svf())


def save_expert(path: str | Path, scene: str, feature_set: str, dim: int, ped_ids: np.ndarray, cols: np.ndarray,
                tr: StateTrajectories, scene_sha256: str | None = None, svf: SVF | None = None) -> SVF:
    """Write the demonstrations (byte-identical for identical inputs, so DVC sees an unchanged output).

    ``scene_sha256``: digest of the ``<scene>.parquet`` they were computed from (train checks it). ``svf``:
    ``tr.svf()`` when the caller has it (:func:`expert_demonstrations`).
    """
    svf = tr.svf() if svf is None else svf
    arrays = dict(states=tr.states, weights=tr.weights, t=tr.t, offsets=tr.offsets, ped_ids=ped_ids, cols=cols,
                  horizon=tr.horizon, reason=tr.reason, steps=tr.steps, svf_states=svf.states, svf_mass=svf.mass,
                  feature_set=np.array(feature_set), dim=np.array(dim), scene=np.array(scene))
    if scene_sha256 is not None:
        arrays["scene_sha256"] = np.array(scene_sha256)
    write_npz(path, arrays)
    return svf


def load_expert(path: str | Path) -> ExpertData:
    """Read ``<scene>.npz`` (written by :func:`save_expert`); InputError naming the file if it is missing,
    damaged (truncated, not a zip, a bad CRC-32, a folder) or its arrays do not fit together."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: expert features not found (run `socialnav features`)")
    rerun = "rerun `socialnav features`"
    z = cast("dict[str, np.ndarray]", read_npz(path, hint=rerun))   # {name: array}, as read_npz documents
    missing = [k for k in REQUIRED if k not in z]
    if missing:
        raise InputError(f"{path}: missing array(s) {missing}; expected {list(REQUIRED)} ({rerun})")
    try:
        d = {k: z[k] for k in REQUIRED}
        scalars = {k: d[k] for k in ("feature_set", "dim", "scene")}
        sha = z.get("scene_sha256")
        if sha is not None:
            scalars["scene_sha256"] = sha
        for key, value in scalars.items():
            kind = "iu" if key == "dim" else "U"
            if value.shape != () or value.dtype.kind not in kind:
                raise ValueError(f"array {key!r}: expected a single {'integer' if key == 'dim' else 'string'}, "
                                 f"got {value.dtype} of shape {value.shape}")
        offsets = d["offsets"]
        n = d["states"].shape[0] if d["states"].ndim >= 1 else -1
        # Checked before np.repeat: a damaged offsets array could ask for any amount of memory.
        if (offsets.ndim != 1 or offsets.size < 1 or offsets.dtype.kind not in "iu" or offsets[0] != 0
                or offsets[-1] != n or (np.diff(offsets) < 0).any()):
            raise ValueError(f"array 'offsets': expected integers non-decreasing from 0 to the {n} states, got "
                             f"{offsets.dtype} of shape {offsets.shape}")
        episode = np.repeat(np.arange(offsets.size - 1), np.diff(offsets))
        tr = StateTrajectories(states=d["states"], weights=d["weights"], episode=episode, t=d["t"], offsets=offsets,
                               horizon=d["horizon"], reason=d["reason"], steps=d["steps"])
        return ExpertData(scene=str(d["scene"]), feature_set=str(d["feature_set"]), dim=int(d["dim"]),
                          ped_ids=d["ped_ids"], cols=d["cols"], trajectories=tr,
                          svf=SVF(states=d["svf_states"], mass=d["svf_mass"]),
                          scene_sha256=None if sha is None else str(sha))
    except (ValueError, TypeError, IndexError) as e:
        raise InputError(f"{path}: arrays do not fit together: {e} ({rerun})") from None
