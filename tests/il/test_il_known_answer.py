"""Known answers for the imitation learners: BC, GAIL and AIRL learn to walk to the goal from straight lines.

The task of ``tests/irl/test_known_answer.py``: sixteen pedestrians, one at a time, walk 3.6 m in straight
lines from one point in 16 directions; the agent starts at rest facing its goal (``init_motion: rest``),
decides every 10 frames and reads ``risk_ext`` (its own speed included: where MEDIRL learns this task).

There the pedestrians walk at 1.2 m/s from their first frame, so the demonstration's first decision jumps
from rest to walking speed, which no action reproduces (+0.225 m/s per decision at most): the speeds in
between are never demonstrated. Behaviour cloning then never learns what to do there (it stops
accelerating at the first undemonstrated speed: covariate shift), and a state-only discriminator scores
them as the agent's. So the imitation learners get the same lines walked the way the agent can walk
them: from rest, at the agent's top acceleration (0.5625 m/s², +0.225 m/s per decision) up to 1.2 m/s.
AIRL, whose reward is learned like MEDIRL's, also learns the original task (last test). Each test uses
its own small budget, as MEDIRL's does; AIRL's is Fu et al.'s form (``airl.entropy_weight: 1``, linear g
and h), which learns this task where the project's default (tanh, 0.1) does not (docs/results.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from socialnav.config import AirlConfig, BcConfig, EnvConfig, FeaturesConfig, GailConfig, RlConfig
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.demos.expert import ExpertData
from socialnav.demos.svf import collect_states
from socialnav.env.replay import EnvParams, Reason
from socialnav.features.core import make_feature_set
from socialnav.il.adversarial import Airl, Gail
from socialnav.il.bc import BehaviourCloning
from socialnav.methods import SelectionRule, method_spec
from socialnav.selection.rules import best_row

N = 16
RL = RlConfig(hidden=32)


def _lines(from_rest: bool, fps: float = 25.0) -> list[np.ndarray]:
    angles = np.linspace(0.0, 2 * np.pi, N, endpoint=False)
    if not from_rest:
        return [straight_track([5.0, 5.0], [1.2 * np.cos(a), 1.2 * np.sin(a)], 76) for a in angles]
    accel, speed, length = 0.225 / 0.4, 1.2, 3.6          # +0.225 m/s per 10-frame decision
    t1 = speed / accel
    s1 = 0.5 * accel * t1 ** 2
    t = np.arange(int(np.ceil((t1 + (length - s1) / speed) * fps)) + 1) / fps
    s = np.minimum(np.where(t < t1, 0.5 * accel * t ** 2, s1 + speed * (t - t1)), length)
    return [np.array([5.0, 5.0]) + s[:, None] * np.array([np.cos(a), np.sin(a)]) for a in angles]


def _task(from_rest: bool):
    scene = scene_from_tracks(_lines(from_rest), [300 * j for j in range(N)])     # never two on screen at once
    env = EnvParams.from_config(EnvConfig(control_every=10, init_motion="rest"), scene.fps)
    fs = make_feature_set("risk_ext", FeaturesConfig(), env)
    cols = np.arange(N)
    tr = collect_states(scene, cols, env, fs)
    assert (tr.reason == Reason.GOAL).all()
    expert = ExpertData(scene=scene.name, feature_set=fs.name, dim=fs.dim, ped_ids=scene.ped_ids, cols=cols,
                        trajectories=tr, svf=tr.svf())
    return scene, env, fs, expert


def _seeded(seed: int) -> dict:
    return dict(rng=np.random.default_rng(seed), generator=torch.Generator().manual_seed(seed))


def _learns(trainer, iterations: int, rule: str | SelectionRule) -> None:
    rows = []
    while trainer.iteration < iterations and not trainer.stopped:
        rows.append(trainer.run_iteration())
        # Under the goal-rate rule the check below holds exactly when some iteration with an SVF difference
        # reaches 0.9 (iteration 0 reaches none), so the first one settles it: the rest of the budget changes nothing.
        last = rows[-1]
        by_goal_rate = (rule if isinstance(rule, str) else rule.name) == "goal_rate"
        if by_goal_rate and last["goal_rate"] >= 0.9 and not math.isnan(last["svf_diff"]):
            break
    assert rows[0]["goal_rate"] == 0.0                     # the untrained policy reaches no goal
    best = best_row(rows, rule)                            # the method's own selection rule (`select`)
    assert best["iteration"] > 0 and best["goal_rate"] >= 0.9


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_bc_learns_to_walk_to_the_goal(seed):
    scene, env, fs, expert = _task(from_rest=True)
    cfg = BcConfig(epochs=30, batch_size=16, holdout=0.25, patience=10)
    _learns(BehaviourCloning(scene, expert, env, fs, cfg, RL, **_seeded(seed)), cfg.epochs,
            method_spec("bc_risk").select_by)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_gail_learns_to_walk_to_the_goal(seed):
    scene, env, fs, expert = _task(from_rest=True)
    cfg = GailConfig(iterations=10, rl_updates_per_iter=40, disc_hidden=32)
    _learns(Gail(scene, expert, env, fs, cfg, RL, **_seeded(seed)), cfg.iterations,
            method_spec("gail_risk").select_by)


@pytest.mark.slow
@pytest.mark.parametrize(("seed", "from_rest"), [(0, True), (1, True), (0, False)],
                         ids=["0-from_rest", "1-from_rest", "0-medirl_task"])   # 2 seeds of the IL task, 1 of MEDIRL's
def test_airl_learns_to_walk_to_the_goal(seed, from_rest):
    scene, env, fs, expert = _task(from_rest=from_rest)
    # Fu et al.'s AIRL as published: the policy's reward log D − log(1 − D) = f − log π, g and h unbounded.
    cfg = AirlConfig(iterations=10, rl_updates_per_iter=40, reward_hidden=32, shaping_hidden=32,
                     reward_output="linear", entropy_weight=1.0, disc_lr=0.01)
    _learns(Airl(scene, expert, env, fs, cfg, RL, **_seeded(seed)), cfg.iterations,
            method_spec("airl_risk").select_by)
