"""Known answer for avoidance: MEDIRL learns to sidestep from demonstrations that sidestep, and not from ones that
walk through (issue 31).

Sixteen pairs, one pair at a time, meet head-on in 16 directions (``socialnav.data.synthetic.head_on_pairs``): the
first of each pair is the demonstration, the second walks at it and never reacts (it is replayed). In the avoiding
scene the demonstration steps 0.8 m to the right and back around the meeting, so it never has a high-risk bin
(docs/method.md §3: apparent safety ≈ the lateral offset, τ = 0.36 m); in the control scene it walks straight
through the other, which no agent can do without contact. The agent reads the paper's ``risk`` features, decides
as the defaults do (every 10 frames and at risk events) and starts with the pedestrian's motion; MEDIRL runs the
default schedule (6 A2C updates per iteration, SGD reward step 0.005) with small nets.

Each run keeps its checkpoint by the training goal rate (``train.select_by: goal_rate``): the smallest SVF difference
picks a policy that sidesteps and then times out short of the goal on every avoiding seed (docs/results.md,
"Known answer for avoidance"). Held out: 16 other directions, halfway between the training ones, at 1.1 m/s.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from socialnav.config import EnvConfig, FeaturesConfig, IrlConfig, RlConfig
from socialnav.data.synthetic import head_on_pairs
from socialnav.env.replay import EnvParams, Reason, ground_truth_contacts
from socialnav.features.core import make_feature_set
from socialnav.irl.medirl import Medirl
from socialnav.selection.rules import best_row
from socialnav.training import greedy_rollout
from tests.support import expert_of

N = 16
ANGLES = np.linspace(0.0, 2 * np.pi, N, endpoint=False)
ITERATIONS = 70
ENV = EnvParams.from_config(EnvConfig(), 25.0)
FS = make_feature_set("risk", FeaturesConfig(), ENV)
RISK = slice(18, 66)          # φ_R of the risk set: 16 bins × [high, medium, low] after φ_GV 8, φ_GA 4, φ_O 6


def _high_risk(states: np.ndarray) -> np.ndarray:
    return states[:, RISK].reshape(len(states), 16, 3)[:, :, 0].any(axis=1)


def _probe() -> np.ndarray:
    """Three states of the risk set, the goal straight ahead and no turn: every bin low (free), then the same with
    the inner or the outer bin straight ahead high (a pedestrian on a collision course)."""
    free = np.zeros(FS.dim + 2, np.uint8)
    free[[0, 8, 12]] = 1                                  # φ_GV sector 0, φ_GA [0, π/8), φ_O [0, 5°)
    free[RISK].reshape(16, 3)[:, 2] = 1
    probe = [free]
    for b in (0, 8):
        x = free.copy()
        x[RISK.start + 3 * b: RISK.start + 3 * b + 3] = (1, 0, 0)
        probe.append(x)
    return np.stack(probe)


def _train(sidestep: float, seed: int):
    scene = head_on_pairs(ANGLES, sidestep=sidestep)
    cols = np.arange(0, 2 * N, 2)
    expert = expert_of(scene, ENV, FS, cols)
    irl = IrlConfig(iterations=ITERATIONS, reward_hidden=64)
    m = Medirl(scene, expert, ENV, FS, irl, RlConfig(hidden=64), learn_reward=True,
               rng=np.random.default_rng(seed), generator=torch.Generator().manual_seed(seed))
    rows, kept = [], {}
    for _ in range(ITERATIONS + 1):
        rows.append(m.run_iteration())
        kept[m.iteration] = ({k: v.clone() for k, v in m.policy.state_dict().items()},
                             {k: v.clone() for k, v in m.reward_net.state_dict().items()})
    held = head_on_pairs(ANGLES + np.pi / N, sidestep=sidestep, speed=1.1)
    found = {}
    for rule in ("svf_diff", "goal_rate"):    # the paper's rule, then the one this test keeps (it prints both: -s)
        best = best_row(rows, rule)
        m.policy.load_state_dict(kept[best["iteration"]][0])
        m.reward_net.load_state_dict(kept[best["iteration"]][1])
        outcome = greedy_rollout(held, np.arange(0, 2 * N, 2), ENV, FS, m.policy).reason   # ends at a contact
        with torch.no_grad():
            reward = m.reward_net(torch.from_numpy(_probe()).float()).squeeze(-1).numpy()
        found[rule] = best, outcome, reward
        print(f"sidestep {sidestep} seed {seed} by {rule}: iteration {best['iteration']}, training goal "
              f"{best['goal_rate']:.2f}; held out: goal {np.mean(outcome == Reason.GOAL):.2f}, contact "
              f"{np.mean(outcome == Reason.COLLISION):.2f}, timeout {np.mean(outcome == Reason.TIMEOUT):.2f}; reward "
              f"free {reward[0]:+.4f}, high risk ahead {reward[1]:+.4f} (inner) {reward[2]:+.4f} (outer); "
              f"iterations reaching every training goal: {sum(r['goal_rate'] >= 0.9 for r in rows)}")
    return scene, cols, expert, rows, *found["goal_rate"]


def test_the_demonstrations_are_what_the_test_says():
    avoid, straight = head_on_pairs(ANGLES, sidestep=0.8), head_on_pairs(ANGLES, sidestep=0.0)
    cols = np.arange(0, 2 * N, 2)
    ea, es = expert_of(avoid, ENV, FS, cols), expert_of(straight, ENV, FS, cols)
    assert (ea.trajectories.reason == Reason.GOAL).all() and (es.trajectories.reason == Reason.GOAL).all()
    assert not ground_truth_contacts(avoid, cols, ENV).any()          # they pass 0.8 m apart
    assert ground_truth_contacts(straight, cols, ENV).all()           # they walk through each other
    assert not _high_risk(ea.trajectories.states).any()
    assert _high_risk(es.trajectories.states).sum() >= N              # the one coming at it, ahead, before contact


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_medirl_learns_to_sidestep_from_demonstrations_that_sidestep(seed):
    _, _, _, rows, best, outcome, reward = _train(0.8, seed)
    assert rows[0]["goal_rate"] == 0.0                    # the untrained policy reaches no goal
    assert best["iteration"] > 0 and best["goal_rate"] >= 0.9
    assert np.mean(outcome == Reason.GOAL) >= 0.9         # held out: the goal without a contact
    assert reward[1:].max() < reward[0]                   # high risk ahead is worth less than a free way ahead


@pytest.mark.slow
def test_the_same_code_does_not_learn_it_from_demonstrations_that_walk_through():
    _, _, _, rows, best, outcome, _ = _train(0.0, 0)
    assert max(r["goal_rate"] for r in rows) < 0.1        # it walks into the other at every iteration
    assert np.mean(outcome == Reason.COLLISION) >= 0.9
