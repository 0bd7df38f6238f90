"""Controllers: known-answer behaviour in hand-built scenes, valid actions everywhere, determinism."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from socialnav.config import BASELINE_METHODS, Params
from socialnav.control import LearnedPolicy, PotentialField, make_controller
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env import KEEP, N_ACTIONS, EnvParams, reset, step
from socialnav.errors import InputError
from socialnav.eval.metrics import episode_metrics
from socialnav.eval.rollout import rollout_scene
from socialnav.features.core import make_feature_set
from socialnav.rl.networks import PolicyNet, RewardNet

PARAMS = Params()
ENV = EnvParams.from_config(PARAMS.env)


def _scene(tracks):
    # Two far-away standing pedestrians span the scene bounds [-10, 10]^2 without coming near.
    n = max(len(t) for t in tracks)
    corners = [np.tile([[-10.0, -10.0]], (n, 1)), np.tile([[10.0, 10.0]], (n, 1))]
    return scene_from_tracks(list(tracks) + corners)


def _empty_walker(n=150):
    return _scene([straight_track((0.0, 0.0), (1.0, 0.5), n)])


def _crossing():
    """Walker 0 goes +x; walker 1 comes head-on -x; walker 2 crosses from below; all meet at the origin."""
    n = 200
    return _scene([straight_track((-4.0, 0.0), (1.0, 0.0), n), straight_track((4.0, 0.05), (-1.0, 0.0), n),
                   straight_track((0.0, -4.0), (0.0, 1.0), n)])


def _run(method, scene, cols, controller=None):
    ctrl = controller or make_controller(method, PARAMS, ENV)
    return rollout_scene(scene, np.asarray(cols), ctrl, ENV, PARAMS.features, method=method, seed=0,
                         dataset="synthetic")


def test_potential_field_drives_straight_in_an_empty_scene():
    (tr,) = _run("potential_field", _empty_walker(), [0])
    m = episode_metrics([tr], ENV.dt).iloc[0]
    assert m["goal_reached"] and m["success"]
    assert m["orientation_total_deg"] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(np.diff(tr.heading), 0.0, atol=1e-12)


def test_potential_field_turns_once_then_drives_straight():
    scene = _empty_walker()
    s, obs = reset(scene, np.array([0]), ENV, heading=np.array([np.arctan2(0.5, 1.0) + np.deg2rad(20.0)]))
    ctrl = PotentialField(ENV, PARAMS.baselines.potential_field)
    ctrl.reset(scene, s)
    headings = [s.heading[0]]
    while not s.done[0]:
        s, obs = step(scene, s, ctrl.act(obs, s), ENV, terminate_on_collision=False)
        headings.append(s.heading[0])
    turns = np.rad2deg(np.abs(np.diff(headings)))
    assert turns[0] == pytest.approx(20.0)
    np.testing.assert_allclose(turns[1:], 0.0, atol=1e-9)
    assert s.at_goal[0]


def test_potential_field_slows_near_pedestrians():
    ctrl = PotentialField(ENV, PARAMS.baselines.potential_field)
    scene = _crossing()
    s, obs = reset(scene, np.array([0]), ENV, frame=np.array([0]), pos=np.array([[3.5, 0.0]]))
    _, speed = ctrl.motion(obs, s)
    assert speed[0] < ctrl.preferred_speed * 0.8


@pytest.mark.parametrize("method", ["potential_field", "social_force", "orca"])
def test_goal_seeking_controllers_reach_the_goal_when_facing_away(method):
    scene = _empty_walker()
    s, obs = reset(scene, np.array([0]), ENV, heading=np.array([np.pi]), speed=np.array([0.0]))
    ctrl = make_controller(method, PARAMS, ENV)
    ctrl.reset(scene, s)
    for _ in range(int(s.horizon[0])):
        s, obs = step(scene, s, ctrl.act(obs, s), ENV, terminate_on_collision=False)
        if s.done[0]:
            break
    assert s.at_goal[0]


def _head_on():
    n = 200
    return _scene([straight_track((-4.0, 0.0), (1.0, 0.0), n), straight_track((4.0, 0.05), (-1.0, 0.0), n)])


@pytest.mark.parametrize("method", ["potential_field", "social_force", "orca"])
def test_avoiding_controllers_keep_more_distance_than_keep_course(method):
    scene = _head_on()
    blind = episode_metrics(_run("keep_course", scene, [0]), ENV.dt).iloc[0]
    assert blind["collisions"] == 1
    m = episode_metrics(_run(method, scene, [0]), ENV.dt).iloc[0]
    assert m["goal_reached"] and m["min_ped_distance"] > blind["min_ped_distance"]
    if method == "potential_field":
        assert m["collisions"] == 0 and m["min_ped_distance"] > 0.3
    if method == "orca":
        # Reciprocal avoidance against a walker that does not react: ORCA takes only half of
        # the manoeuvre, so it ends right at the contact distance (0.24 m) instead of past it.
        assert m["min_ped_distance"] > 0.2


def test_keep_course_and_ground_truth_actions():
    scene = _crossing()
    (k,) = _run("keep_course", scene, [0])
    assert (k.actions == KEEP).all()
    (g,) = _run("ground_truth", scene, [0])
    assert (g.actions == -1).all()
    np.testing.assert_allclose(g.pos, scene.positions[g.frames, 0], atol=1e-6)


def test_constant_velocity_accelerates_to_the_pedestrian_velocity_from_rest():
    params = Params(env={"init_motion": "rest"})
    env = EnvParams.from_config(params.env)
    scene = _empty_walker()
    ctrl = make_controller("constant_velocity", params, env)
    (tr,) = rollout_scene(scene, np.array([0]), ctrl, env, params.features, method="constant_velocity", seed=0,
                          dataset="synthetic")
    assert tr.speed[0] == 0.0 and tr.speed[-1] == pytest.approx(np.hypot(1.0, 0.5), abs=0.06)


def _check_traces(traces, cols):
    assert [t.col for t in traces] == list(cols)
    for t in traces:
        a = t.actions
        assert ((a >= 0) & (a < N_ACTIONS)).all() or (a == -1).all()
        assert t.risk_levels.shape == (t.n_steps + 1, 16) and set(np.unique(t.risk_levels)) <= {0, 1, 2}
        assert t.reason in (1, 3)


@pytest.mark.parametrize("method", BASELINE_METHODS)
def test_every_baseline_runs_on_synthetic_and_real_scenes(method, real_scene_factory):
    synthetic = _crossing()
    _check_traces(_run(method, synthetic, [0, 1, 2]), [0, 1, 2])
    real = real_scene_factory("students001")
    cols = [0, 5, 17]
    first = _run(method, real, cols)
    _check_traces(first, cols)
    again = _run(method, real, cols)
    for a, b in zip(first, again):
        np.testing.assert_array_equal(a.pos, b.pos)


def _learned(feature_set="risk", reward=True):
    torch.manual_seed(0)
    fs = make_feature_set(feature_set, PARAMS.features, ENV)
    return LearnedPolicy(ENV, "irl_" + feature_set, PolicyNet(fs.dim, 32), fs,
                         RewardNet(fs.dim + 2, 16) if reward else None)


def test_learned_policy_is_greedy_over_its_logits(real_scene_factory):
    ctrl = _learned()
    real = real_scene_factory("students001")
    s, obs = reset(real, np.arange(10), ENV)
    ctrl.reset(real, s)
    phi = ctrl.feature_set(obs)
    logits, _ = ctrl.policy(torch.as_tensor(phi, dtype=torch.float32))
    np.testing.assert_array_equal(ctrl.act(obs, s), logits.argmax(1).numpy())
    np.testing.assert_array_equal(ctrl.act(obs, s, features=phi), ctrl.act(obs, s))
    traces = _run("irl_risk", real, [0, 1, 2], controller=ctrl)
    _check_traces(traces, [0, 1, 2])
    assert all(t.reward is not None and t.reward.shape == (t.n_steps + 1,) for t in traces)
    sam = _learned("sam_gc", reward=False)
    _check_traces(_run("irl_sam_gc", real, [3], controller=sam), [3])


def test_make_controller_errors_and_checkpoint_loading(monkeypatch):
    with pytest.raises(InputError, match="expected one of"):
        make_controller("nope", PARAMS, ENV)
    with pytest.raises(InputError, match="checkpoint"):
        make_controller("irl_risk", PARAMS, ENV)
    import socialnav.rl.checkpoint as ck

    monkeypatch.setattr(ck, "load_policy", lambda path: (PolicyNet(66, 8), None, {"feature_set": "risk"}))
    ctrl = make_controller("rl_risk", PARAMS, ENV, checkpoint="x.pt")
    assert isinstance(ctrl, LearnedPolicy) and ctrl.feature_set.name == "risk" and ctrl.reward_net is None


def test_learned_policy_with_a_control_interval_replays_its_training_dynamics():
    # Evaluation steps every frame and the controller decides every k-th; training steps one decision
    # (k frames) at a time. Same policy, same scene: the same actions and the same positions at decisions.
    from socialnav.env.replay import step_decision
    from socialnav.rl.a2c import greedy_actor

    k = 5
    env = EnvParams.from_config(PARAMS.env.model_copy(update={"control_every": k}))
    scene = _scene([straight_track((0.0, 0.0), (1.0, 0.5), 150), straight_track((0.5, 3.0), (0.8, -0.6), 150)])
    torch.manual_seed(3)
    fs = make_feature_set("risk", PARAMS.features, env)
    ctrl = LearnedPolicy(env, "irl_risk", PolicyNet(fs.dim, 32), fs)
    trace = rollout_scene(scene, np.array([0]), ctrl, env, PARAMS.features, method="irl_risk", seed=0,
                          dataset="synthetic")[0]
    held = trace.actions[np.arange(trace.actions.size) % k != 0]
    assert (held == env.actions.keep).all()
    act = greedy_actor(ctrl.policy)
    s, obs = reset(scene, np.array([0]), env)
    n_dec = trace.actions.size // k
    for j in range(n_dec):
        a = act(obs, fs(obs))
        assert a[0] == trace.actions[j * k], f"decision {j}"
        s, obs = step_decision(scene, s, a, env, terminate_on_collision=False)
        np.testing.assert_allclose(s.pos[0], trace.pos[(j + 1) * k], atol=1e-9)


def test_keep_course_uses_the_tables_keep_action_whatever_the_table():
    # A table whose zero heading change is not at index 3: action 17 would turn -30 deg every step.
    cfg = PARAMS.env.model_copy(update={"heading_deltas_deg": [-60.0, -50.0, -40.0, -30.0, -20.0, -10.0, 0.0]})
    env = EnvParams.from_config(cfg)
    scene = _empty_walker()
    trace = rollout_scene(scene, np.array([0]), make_controller("keep_course", PARAMS, env), env, PARAMS.features,
                          method="keep_course", seed=0, dataset="synthetic")[0]
    assert env.actions.keep == 20 and (trace.actions == 20).all()
    np.testing.assert_allclose(trace.heading, trace.heading[0])
