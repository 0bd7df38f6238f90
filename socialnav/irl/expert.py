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

import numpy as np

from socialnav.errors import InputError
from socialnav.io import atomic_path
from socialnav.irl.svf import SVF, StateTrajectories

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
                                reason=tr.reason[:n], steps=tr.steps[:n])
        return ExpertData(scene=self.scene, feature_set=self.feature_set, dim=self.dim, ped_ids=self.ped_ids[:n],
                          cols=self.cols[:n], trajectories=sub, svf=sub.svf())


def save_expert(path: str | Path, scene: str, feature_set: str, dim: int, ped_ids: np.ndarray, cols: np.ndarray,
                tr: StateTrajectories) -> SVF:
    svf = tr.svf()
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez_compressed(
                f, states=tr.states, weights=tr.weights, t=tr.t, offsets=tr.offsets, ped_ids=ped_ids, cols=cols,
                horizon=tr.horizon, reason=tr.reason, steps=tr.steps, svf_states=svf.states, svf_mass=svf.mass,
                feature_set=np.array(feature_set), dim=np.array(dim), scene=np.array(scene))
    return svf


def load_expert(path: str | Path) -> ExpertData:
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: expert features not found (run `socialnav features`)")
    with np.load(path) as z:
        missing = [k for k in REQUIRED if k not in z.files]
        if missing:
            raise InputError(f"{path}: missing array(s) {missing}; expected {list(REQUIRED)}")
        d = {k: z[k] for k in REQUIRED}
    offsets = d["offsets"]
    episode = np.repeat(np.arange(offsets.size - 1), np.diff(offsets))
    tr = StateTrajectories(states=d["states"], weights=d["weights"], episode=episode, t=d["t"], offsets=offsets,
                           horizon=d["horizon"], reason=d["reason"], steps=d["steps"])
    return ExpertData(scene=str(d["scene"]), feature_set=str(d["feature_set"]), dim=int(d["dim"]),
                      ped_ids=d["ped_ids"], cols=d["cols"], trajectories=tr,
                      svf=SVF(states=d["svf_states"], mass=d["svf_mass"]))
