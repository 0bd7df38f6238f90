"""Compile every kernel of :mod:`socialnav.env.kernels` into numba's on-disk cache: ``python -m socialnav.env.warm``
(``make setup`` runs it), so that no stage pays the compilation (10–20 s) on its first call.

Apart from the kernels so that the stages, which import the kernels, do not import the synthetic scene this
needs (their DVC dependencies list what they import).
"""

from __future__ import annotations

import numpy as np

from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env.kernels import (
    advance,
    goal_features,
    held_contacts,
    held_motion,
    interval_events,
    levels_one_hot,
    observe,
    risk_levels,
    sample_rows,
    table_add,
)


def warm() -> None:
    """Compile (or load from numba's cache) every kernel's one signature on a tiny synthetic scene."""
    scene = scene_from_tracks([straight_track((0.0, 0.0), (1.0, 0.0), 30), straight_track((3.0, 0.2), (-1.0, 0.0), 30),
                               straight_track((1.0, 1.0), (0.0, -1.0), 20)], starts=[0, 0, 5])
    B, k = 2, 4
    idx, frame, col = np.arange(B), np.zeros(B, np.int64), np.arange(B)
    pos, heading, speed = np.zeros((B, 2)), np.zeros(B), np.ones(B)
    dh, dv = np.zeros(35), np.zeros(35)
    mpos, mheading, mspeed, stride = held_motion(pos, heading, speed, np.zeros(B, np.int64), dh, dv, 0, 1.5, 0.04,
                                                 scene.bounds, k)
    ped_pos, ped_vel, mask, rel, d2 = observe(scene, frame, col, pos)
    constants = (0.45, 0.1, 0.01, 1e-4, np.pi / 4)
    held_contacts(scene, idx, frame, col, stride, mpos, 0.4, 1e-3, B)
    rule = (False, 1.35, *constants)
    interval_events(scene, idx, frame, col, pos, heading, speed, stride, mpos, mheading, mspeed, rule, 1e-3, B)
    no, zero = np.zeros(B, bool), np.zeros(B, np.int64)
    state = (col, frame, zero, zero + 10, pos, heading, heading, speed, pos, no, np.zeros(B, np.int8), no, no, no,
             zero, no)
    table_add(np.zeros((3, 4), np.uint8), np.zeros((4, 4), np.uint8), np.full(8, -1, np.int64), 0)
    sample_rows(np.ones((2, 3)), np.zeros(B, np.int64), np.zeros(B))
    goal_features(pos, pos + 1.0, heading, heading, np.ones(3), np.ones(5), np.pi / 4)
    levels_one_hot(risk_levels(rel, ped_vel, d2, heading, speed, 1.35, constants))
    for r in (None, rule):
        advance(scene, state, (mpos, mheading, mspeed, stride), 0.04, 0.4, True, r, 1e-3)


if __name__ == "__main__":   # pragma: no cover - make setup's warm-up
    warm()
