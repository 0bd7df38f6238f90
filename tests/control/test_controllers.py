"""Controllers: known-answer behaviour in hand-built scenes, valid actions everywhere, determinism."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from socialnav.config import BASELINE_METHODS, Params
from socialnav.control.baselines import PotentialField
from socialnav.control.learned import LearnedPolicy
from socialnav.control.registry import make_controller
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env.actions import N_ACTIONS
from socialnav.env.replay import EnvParams, reset, step, step_decision
from socialnav.errors import InputError
from socialnav.eval.metrics import episode_metrics
from socialnav.eval.rollout import rollout_scene
from socialnav.features.core import make_feature_set
from socialnav.rl.networks import PolicyNet, RewardNet

PARAMS = Params()
ENV = EnvParams.from_config(PARAMS.env, fps=25.0)


def _make(method, env=ENV, **kwargs):
    return make_controller(method, env, PARAMS.baselines, PARAMS.features, **kwargs)


def _metrics(traces):
    return episode_metrics(traces, ENV.dt, PARAMS.eval.intimate, PARAMS.eval.personal)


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
    ctrl = controller or _make(method)
    return rollout_scene(scene, np.asarray(cols), ctrl, ENV, PARAMS.features, method=method, seed=0,
                         dataset="synthetic")


def test_potential_field_drives_straight_in_an_empty_scene():
    (tr,) = _run("potential_field", _empty_walker(), [0])
    m = _metrics([tr]).iloc[0]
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
    assert speed[0] < PARAMS.baselines.potential_field.preferred_speed * 0.8


@pytest.mark.parametrize("method", ["potential_field", "social_force", "orca"])
def test_goal_seeking_controllers_reach_the_goal_when_facing_away(method):
    scene = _empty_walker()
    s, obs = reset(scene, np.array([0]), ENV, heading=np.array([np.pi]), speed=np.array([0.0]))
    ctrl = _make(method)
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
    blind = _metrics(_run("keep_course", scene, [0])).iloc[0]
    assert blind["collisions"] == 1
    m = _metrics(_run(method, scene, [0])).iloc[0]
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
    assert (k.actions == ENV.actions.keep).all()
    (g,) = _run("ground_truth", scene, [0])
    assert (g.actions == -1).all()
    np.testing.assert_allclose(g.pos, scene.positions[g.frames, 0], atol=1e-6)


def _l_walker():
    """Walks 2 s along +x, then 2 s along +y, at 1 m/s: mean speed 1 m/s, goal 2·√2 m away at 45°."""
    leg = straight_track((0.0, 0.0), (1.0, 0.0), 51)
    turn = straight_track((2.0, 0.0), (0.0, 1.0), 51)
    return _scene([np.concatenate([leg, turn[1:]])])


def test_straight_to_goal_heads_for_the_goal_at_the_pedestrians_mean_speed():
    scene = _l_walker()
    assert scene.mean_speeds(np.array([0]))[0] == pytest.approx(1.0, abs=1e-4)
    (tr,) = _run("straight_to_goal", scene, [0])
    m = _metrics([tr]).iloc[0]
    assert m["success"] and tr.n_steps < 100                       # the straight line is shorter than the L
    turned = slice(5, None)                                        # 45° from the initial +x heading: 5 turns
    to_goal = np.arctan2(2.0 - tr.pos[:, 1], 2.0 - tr.pos[:, 0])
    dq, vq = np.deg2rad(10.0), 0.1125                              # the action quanta
    assert np.abs(np.angle(np.exp(1j * (tr.heading - to_goal))))[turned].max() <= dq
    assert np.abs(tr.speed - 1.0).max() <= vq
    assert m["path_length_ratio"] < 1.05


def test_straight_to_goal_from_rest_accelerates_to_the_mean_speed_and_ignores_pedestrians():
    env = EnvParams.from_config(PARAMS.env.model_copy(update={"init_motion": "rest"}), fps=25.0)
    scene = _empty_walker()
    (tr,) = rollout_scene(scene, np.array([0]), _make("straight_to_goal", env), env, PARAMS.features,
                          method="straight_to_goal", seed=0, dataset="synthetic")
    v = np.hypot(1.0, 0.5)
    assert tr.speed[0] == 0.0 and tr.reason == 1
    assert np.abs(tr.speed[20:] - v).max() <= 0.1125
    # Head-on: it walks straight through the oncoming walker, like keep course.
    blind = _metrics(_run("straight_to_goal", _head_on(), [0])).iloc[0]
    assert blind["collisions"] == 1 and blind["orientation_total_deg"] == pytest.approx(0.0, abs=1e-9)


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
        _make("nope")
    with pytest.raises(InputError, match="checkpoint"):
        _make("irl_risk")
    import socialnav.rl.checkpoint as ck

    monkeypatch.setattr(ck, "load_policy", lambda path: (PolicyNet(66, 8), None, {"feature_set": "risk"}))
    ctrl = _make("rl_risk", checkpoint="x.pt")
    assert isinstance(ctrl, LearnedPolicy) and ctrl.feature_set.name == "risk" and not ctrl.has_reward


def test_learned_policy_with_a_control_interval_replays_its_training_dynamics():
    # Evaluation steps every frame and the controller decides every k-th; training steps one decision
    # (k frames) at a time. Same policy, same scene: the same actions and the same positions at decisions.
    from socialnav.rl.a2c import greedy_actor

    k = 5
    env = EnvParams.from_config(PARAMS.env.model_copy(update={"control_every": k}), fps=25.0)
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


def test_keeping_course_uses_the_tables_keep_action_whatever_the_table():
    # A table whose zero heading change is not at index 3: action 17 would turn -30 deg every step.
    # keep_course, the learned policy's hold between decisions and step_decision's hold all keep
    # heading and speed.
    k = 5
    cfg = PARAMS.env.model_copy(update={"heading_deltas_deg": [-60.0, -50.0, -40.0, -30.0, -20.0, -10.0, 0.0],
                                        "control_every": k})
    env = EnvParams.from_config(cfg, fps=25.0)
    assert env.actions.keep == 20 and env.actions.dh[17] != 0
    scene = _empty_walker()
    trace = rollout_scene(scene, np.array([0]), _make("keep_course", env), env, PARAMS.features,
                          method="keep_course", seed=0, dataset="synthetic")[0]
    assert (trace.actions == 20).all()
    np.testing.assert_allclose(trace.heading, trace.heading[0])
    np.testing.assert_allclose(trace.speed, trace.speed[0])

    torch.manual_seed(0)
    fs = make_feature_set("risk", PARAMS.features, env)
    learned = LearnedPolicy(env, "irl_risk", PolicyNet(fs.dim, 16), fs)
    trace = rollout_scene(scene, np.array([0]), learned, env, PARAMS.features, method="irl_risk", seed=0,
                          dataset="synthetic")[0]
    held = np.arange(trace.n_steps) % k != 0
    assert (trace.actions[held] == 20).all()
    after_hold = np.flatnonzero(held) + 1                         # each held step keeps the heading and speed
    np.testing.assert_allclose(trace.heading[after_hold], trace.heading[after_hold - 1])
    np.testing.assert_allclose(trace.speed[after_hold], trace.speed[after_hold - 1])

    s, _ = reset(scene, np.array([0]), env)
    s1, _ = step_decision(scene, s, np.array([env.actions.index(0, 3)]), env)   # -60 deg, +0.1125 m/s, then hold
    np.testing.assert_allclose(s1.heading, s.heading - np.deg2rad(60.0))
    np.testing.assert_allclose(s1.speed, s.speed + 0.1125)
    step_len = np.hypot(*(s1.pos - s.pos).T) / k
    np.testing.assert_allclose(step_len, s1.speed * env.dt, rtol=1e-9)   # straight: k equal steps in one line
