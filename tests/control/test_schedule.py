"""Decision schedules: evaluation decides where training does (every k frames, and at the env.decide_on events),
and the <controller>_k<N> baselines decide on that schedule with their controller's action."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from socialnav.config import Params
from socialnav.control.baselines import PotentialField, Scheduled
from socialnav.control.learned import LearnedPolicy
from socialnav.control.registry import make_controller
from socialnav.env.replay import EnvParams, reset, step_decision, take
from socialnav.errors import InputError
from socialnav.eval.rollout import rollout_scene
from socialnav.features.core import make_feature_set
from socialnav.rl.a2c import greedy_actor
from socialnav.rl.networks import PolicyNet


@pytest.fixture(scope="module")
def zara(real_scene_factory):
    return real_scene_factory("crowds_zara01")


def _params(decide_on: str) -> Params:
    return Params.model_validate({"env": {"decide_on": decide_on}})


@pytest.mark.parametrize("decide_on", ["interval", "new_high", "any_change"])
def test_evaluation_decides_at_the_frames_and_positions_of_training(zara, decide_on):
    # The same greedy policy stepped with training's vectorised decision step and evaluated frame by frame:
    # the same decision frames and, at each, bit-identical positions.
    params = _params(decide_on)
    env = EnvParams.from_config(params.env, fps=zara.fps)
    fs = make_feature_set("risk", params.features, env)
    policy = PolicyNet(fs.dim, 32, generator=torch.Generator().manual_seed(5))
    cols = np.arange(0, zara.n_peds, 4)
    traces = rollout_scene(zara, cols, LearnedPolicy(env, "irl_risk", policy, fs), env, params.features,
                           method="irl_risk", seed=0, dataset="zara")
    act = greedy_actor(policy)
    s, obs = reset(zara, cols, env)
    rows = np.arange(cols.size)
    gaps = []                                   # frames between consecutive decisions of a running episode
    for _ in range(40):
        before = s.t
        s, obs = step_decision(zara, s, act(obs, fs(obs)), env, terminate_on_collision=False, events=fs.events)
        for row, t, p in zip(rows, s.t, s.pos):
            tr = traces[row]
            if t < tr.pos.shape[0]:
                assert np.array_equal(tr.pos[t], p), (row, t)
        gaps.append((s.t - before)[~s.done])
        keep = np.flatnonzero(~s.done)
        if keep.size == 0:
            break
        s, obs = take(zara, s, keep)
        rows = rows[keep]
    gaps = np.concatenate(gaps)
    if decide_on == "interval":
        assert (gaps == 10).all()
    else:
        assert gaps.min() >= 1 and gaps.max() == 10 and (gaps < 10).any()


def test_a_scheduled_baseline_holds_its_controllers_action_between_decisions(zara):
    params = _params("interval")
    env = EnvParams.from_config(params.env, fps=zara.fps)
    ctrl = make_controller("potential_field_k10", env, params.baselines, params.features)
    assert isinstance(ctrl, Scheduled) and ctrl.name == "potential_field_k10" and ctrl.feature_set is None
    cols = np.arange(20)
    (trace, *_) = rollout_scene(zara, cols, ctrl, env, params.features, method="potential_field_k10", seed=0,
                                dataset="zara")
    held = np.arange(trace.actions.size) % 10 != 0
    assert (trace.actions[held] == env.actions.keep).all()
    # At each decision, the potential field's own action for that state.
    pf = PotentialField(env, params.baselines.potential_field)
    s, obs = reset(zara, cols[:1], env)
    pf.reset(zara, s)
    for j in range(trace.actions.size // 10):
        a = pf.act(obs, s)
        assert a[0] == trace.actions[j * 10], j
        s, obs = step_decision(zara, s, a, env, terminate_on_collision=False)
    # With events on it re-decides inside intervals, and reads the risk features for it.
    ev = _params("any_change")
    env_ev = EnvParams.from_config(ev.env, fps=zara.fps)
    on = make_controller("potential_field_k10", env_ev, ev.baselines, ev.features)
    assert on.feature_set is not None and on.feature_set.name == "risk"
    traces = rollout_scene(zara, cols, on, env_ev, ev.features, method="potential_field_k10", seed=0, dataset="zara")
    inside = np.concatenate([t.actions[np.arange(t.actions.size) % 10 != 0] for t in traces])
    assert (inside != env.actions.keep).any()


def test_scheduled_names():
    params = Params()
    env = EnvParams.from_config(params.env, fps=25.0)
    assert make_controller("orca_k3", env, params.baselines, params.features).schedule.every == 3
    for bad in ("keep_course_k10", "potential_field_k0", "ground_truth_k5", "potential_field_10"):
        with pytest.raises(InputError, match="unknown method"):
            make_controller(bad, env, params.baselines, params.features)
