"""Known-answer, invariance and determinism tests of the feature sets (docs/method.md §3)."""

from __future__ import annotations

import numpy as np
import pytest

from socialnav.config import FEATURE_SETS, EnvConfig, FeaturesConfig
from socialnav.env.replay import EnvParams, Observation, make_observation, reset, step, wrap_angle
from socialnav.errors import InputError
from socialnav.features.core import make_feature_set, risk_levels, with_terminal_bits

P = EnvParams.from_config(EnvConfig(), fps=25.0)
CFG = FeaturesConfig()
RISK = make_feature_set("risk", CFG, P)
HIGH, MED, LOW = 0, 1, 2


def obs_of(agent=(0.0, 0.0), heading=0.0, speed=0.0, peds=(), goal=(5.0, 0.0), prev_heading=None):
    """One-episode observation; ``peds`` = [((x, y), (vx, vy)), ...]."""
    peds = list(peds) or [((99.0, 99.0), (0.0, 0.0))]
    real = [p for p in peds if p[0] != (99.0, 99.0)]
    K = len(peds)
    return make_observation(
        pos=np.array([agent], np.float64), heading=np.array([heading]), speed=np.array([speed]),
        prev_heading=np.array([heading if prev_heading is None else prev_heading]),
        goal=np.array([goal], np.float64),
        ped_pos=np.array([[p[0] for p in peds]], np.float32), ped_vel=np.array([[p[1] for p in peds]], np.float32),
        ped_mask=np.array([[True] * len(real) + [False] * (K - len(real))]))


def risk_bins(obs) -> np.ndarray:
    """[16] level per bin (0 high, 1 medium, 2 low) from the one-hot block."""
    block = RISK(obs)[0, 18:].reshape(16, 3)
    assert (block.sum(axis=1) == 1).all()
    return block.argmax(axis=1)


def test_dims_and_dtype():
    dims = {"risk": 66, "risk_ext": 80, "sam_gc": 89, "vasquez_f1_gc": 30, "vasquez_f3_gc": 21, "risk_ttc": 82}
    o = obs_of(peds=[((0.5, 0.1), (-1.0, 0.0))])
    for name in FEATURE_SETS:
        fs = make_feature_set(name, CFG, P)
        out = fs(o)
        assert fs.dim == dims[name] and out.shape == (1, dims[name]) and out.dtype == np.uint8


def test_unknown_feature_set():
    with pytest.raises(InputError, match="unknown feature set 'riks'"):
        make_feature_set("riks", CFG, P)


@pytest.mark.parametrize("agent_speed", [0.0, 1.0])
def test_risk_pedestrian_walking_at_agent_is_high(agent_speed):
    lv = risk_bins(obs_of(speed=agent_speed, peds=[((0.5, 0.0), (-1.0, 0.0))]))
    assert lv[0] == HIGH                                # inner ring, front sector
    assert (np.delete(lv, 0) == LOW).all()


def test_risk_walking_away_is_low_alongside_is_medium():
    assert risk_bins(obs_of(speed=0.0, peds=[((0.5, 0.0), (1.0, 0.0))]))[0] == LOW
    # both walking +x, different speeds: unit vectors cancel -> medium
    assert risk_bins(obs_of(speed=1.0, peds=[((0.5, 0.0), (0.4, 0.0))]))[0] == MED
    # crossing in front of a moving agent: alpha = 45 deg, apparent safety 0.5 m > tau -> medium
    assert risk_bins(obs_of(speed=1.0, peds=[((0.5, 0.0), (0.0, 1.0))]))[0] == MED


def test_risk_beyond_r2_has_no_effect_and_outer_ring():
    assert (risk_bins(obs_of(peds=[((1.4, 0.0), (-1.0, 0.0))])) == LOW).all()
    lv = risk_bins(obs_of(peds=[((1.0, 0.0), (-1.0, 0.0))]))
    assert lv[8] == HIGH and lv[0] == LOW               # outer ring, front sector


def test_risk_sector_is_relative_to_heading_and_max_over_bin():
    # Pedestrian on the agent's left (+y) when heading +x -> sector 2; heading +y -> sector 0.
    ped = [((0.0, 0.5), (0.0, -1.0))]
    assert risk_bins(obs_of(heading=0.0, peds=ped))[2] == HIGH
    assert risk_bins(obs_of(heading=np.pi / 2, peds=ped))[0] == HIGH
    # Two pedestrians in one bin: the highest risk wins.
    lv = risk_bins(obs_of(peds=[((0.5, 0.0), (1.0, 0.0)), ((0.6, 0.05), (-1.0, 0.0))]))
    assert lv[0] == HIGH


def test_goal_vector_and_angle():
    f = RISK(obs_of(goal=(5.0, 0.0)))[0]
    assert f[0] == 1 and f[8] == 1                      # sector 0, angle bin 0
    f = RISK(obs_of(goal=(-5.0, 0.0)))[0]
    assert f[4] == 1 and f[11] == 1                     # behind: sector 4, last angle bin
    f = RISK(obs_of(goal=(0.0, 5.0)))[0]
    assert f[2] == 1 and f[10] == 1                     # left: sector 2, bin [pi/4, 3pi/4)
    f = RISK(obs_of(goal=(5.0, -5.0 * np.tan(np.deg2rad(30)))))[0]
    assert f[7] == 1 and f[9] == 1                      # -30 deg: sector 7, bin [pi/8, pi/4)


def test_orientation_change_bins_for_each_heading_action():
    # Each of the 7 heading actions from heading 0.7 rad (not a round number on purpose).
    scene_cfg = EnvConfig()
    from socialnav.data.synthetic import scene_from_tracks, straight_track

    scene = scene_from_tracks([straight_track((1, 1), (0.6, 0.5), 50)] * 1)
    expected = {0: 3, 1: 2, 2: 1, 3: 0, 4: 1, 5: 2, 6: 3}   # |30|->[25,45), |20|->[15,25), |10|->[5,15), 0->[0,5)
    cols = np.zeros(7, np.int64)
    s, obs = reset(scene, cols, EnvParams.from_config(scene_cfg, fps=scene.fps), heading=np.full(7, 0.7))
    assert (RISK(obs)[:, 12] == 1).all()                 # first step counts as no change
    s, obs = step(scene, s, np.arange(7) + 14, P)
    bins = RISK(obs)[:, 12:18].argmax(axis=1)
    assert bins.tolist() == [expected[i] for i in range(7)]
    # Driving straight at constant speed: bin 0 at every step.
    s, obs = reset(scene, np.zeros(1, np.int64), P, goal=np.array([[40.0, 40.0]]))
    for _ in range(20):
        s, obs = step(scene, s, np.array([17]), P)
        assert RISK(obs)[0, 12] == 1


@pytest.mark.parametrize("name", FEATURE_SETS)
def test_rotation_invariance(name):
    fs = make_feature_set(name, CFG, P)
    rng = np.random.default_rng(1)
    K = 12
    agent = rng.uniform(-2, 2, 2)
    peds = agent + rng.uniform(-1.5, 1.5, (K, 2))
    vel = rng.uniform(-1.2, 1.2, (K, 2))
    heading, goal = 0.3, agent + np.array([3.0, 1.0])
    base = None
    for ang in (0.0, 0.7, 2.0, -2.9, np.pi):
        R = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
        o = obs_of(agent=tuple(R @ agent), heading=heading + ang, speed=0.8, prev_heading=heading + ang - 0.2,
                   goal=tuple(R @ goal), peds=[(tuple(R @ p), tuple(R @ v)) for p, v in zip(peds, vel)])
        out = fs(o)
        if base is None:
            base = out
        np.testing.assert_array_equal(out, base)


@pytest.mark.parametrize("name", FEATURE_SETS)
def test_deterministic_and_batch_independent(name, real_scene_factory):
    scene = real_scene_factory("students003")
    fs = make_feature_set(name, CFG, P)
    cols = np.arange(scene.n_peds)
    rng = np.random.default_rng(0)
    s, _ = reset(scene, cols, P)
    outs = []
    for _ in range(5):
        s, obs = step(scene, s, rng.integers(0, 35, cols.size), P)
        outs.append(fs(obs))
    s1, _ = reset(scene, cols[:1], P)
    rng = np.random.default_rng(0)
    for k in range(5):
        s1, obs1 = step(scene, s1, rng.integers(0, 35, cols.size)[:1], P)
        np.testing.assert_array_equal(fs(obs1)[0], outs[k][0])
    # bit-identical rerun
    s, _ = reset(scene, cols, P)
    rng = np.random.default_rng(0)
    for k in range(5):
        s, obs = step(scene, s, rng.integers(0, 35, cols.size), P)
        np.testing.assert_array_equal(fs(obs), outs[k])


def test_risk_levels_read_the_risk_block_wherever_it_is(real_scene_factory):
    scene = real_scene_factory("students003")
    s, obs = reset(scene, np.arange(scene.n_peds), P)
    for _ in range(3):
        s, obs = step(scene, s, np.full(s.batch, P.actions.keep), P)
    computed = risk_levels(obs, CFG)
    assert computed.shape == (scene.n_peds, 16) and computed.dtype == np.int8 and (computed == HIGH).any()
    for name, where in (("risk", slice(18, 66)), ("risk_ext", slice(18, 66)), ("sam_gc", None)):
        fs = make_feature_set(name, CFG, P)
        assert fs.block_slice("risk") == where
        np.testing.assert_array_equal(risk_levels(obs, CFG, fs(obs), fs), computed)
    assert make_feature_set("sam_gc", CFG, P).block_slice("goal_vector") == slice(71, 79)


def test_wrap_angle_is_half_open_at_minus_pi():
    a = np.array([-np.pi, np.pi, 3 * np.pi, -3 * np.pi, 0.1 - 2 * np.pi, 2 * np.pi])
    np.testing.assert_allclose(wrap_angle(a), [np.pi, np.pi, np.pi, np.pi, 0.1, 0.0], atol=1e-12)
    # The goal-vector sector and goal-angle bin of a goal straight behind do not depend on the side of ±pi.
    behind = make_observation(np.zeros((2, 2)), np.array([0.0, 0.0]), np.zeros(2), np.zeros(2),
                              np.array([[-1.0, 1e-17], [-1.0, -1e-17]]), np.zeros((2, 1, 2)), np.zeros((2, 1, 2)),
                              np.zeros((2, 1), bool))
    g = RISK(behind)
    np.testing.assert_array_equal(g[0, :12], g[1, :12])
    assert g[0, 4] == 1 and g[0, 8 + 3] == 1                             # sector 4 (behind), |angle| >= 3π/4


def test_risk_ext_speed_and_intimate():
    fs = make_feature_set("risk_ext", CFG, P)
    f = fs(obs_of(speed=0.95, peds=[((0.0, -0.3), (0.0, 0.0))]))[0]
    assert f[66 + 3] == 1                               # 0.95 m/s / 0.3 -> bin 3
    assert f[72 + 6] == 1 and f[72:80].sum() == 1      # right-hand sector


def _ttc(obs) -> np.ndarray:
    """[4] bin (0: < 1 s, 1: 1-2 s, 2: 2-4 s, 3: none) of each 90° sector (ahead, left, behind, right)."""
    block = make_feature_set("risk_ttc", CFG, P)(obs)[0, 66:].reshape(4, 4)
    assert (block.sum(axis=1) == 1).all()
    return block.argmax(axis=1)


def test_risk_ttc_times_to_contact_by_hand():
    # Contact at a centre distance of 0.24 m (two 0.12 m discs).
    # A walker 2 m ahead coming at the standing agent at 1 m/s: (2 - 0.24) / 1 = 1.76 s, ahead.
    assert _ttc(obs_of(peds=[((2.0, 0.0), (-1.0, 0.0))])).tolist() == [1, 3, 3, 3]
    # The agent walks at 1.5 m/s at a standing one 3.5 m ahead: 3.26 / 1.5 = 2.17 s; the risk block (1.35 m) sees
    # nothing, the TTC block (4 m) does.
    o = obs_of(speed=1.5, peds=[((3.5, 0.0), (0.0, 0.0))])
    assert _ttc(o).tolist() == [2, 3, 3, 3] and (risk_bins(o) == LOW).all()
    # One 1 m to the left, crossing towards the agent's path at 2 m/s, passes 0 m away in 0.5 s: contact after
    # (1 - 0.24) / 2 = 0.38 s.
    assert _ttc(obs_of(peds=[((0.0, 1.0), (0.0, -2.0))])).tolist() == [3, 0, 3, 3]
    # Overlapping already: 0 s; behind and walking away: none; passing 0.5 m wide: none.
    assert _ttc(obs_of(peds=[((-0.1, -0.1), (0.0, 0.0))])).tolist()[2:] in ([0, 3], [3, 0])
    assert _ttc(obs_of(peds=[((-1.0, 0.0), (-1.0, 0.0))])).tolist() == [3, 3, 3, 3]
    assert _ttc(obs_of(peds=[((2.0, 0.5), (-1.0, 0.0))])).tolist() == [3, 3, 3, 3]
    # The smallest time of a sector counts; 4.2 m away is not looked at.
    two = obs_of(peds=[((3.0, 0.0), (-1.0, 0.0)), ((1.0, 0.0), (-1.0, 0.0)), ((4.2, 0.0), (-9.0, 0.0))])
    assert _ttc(two).tolist() == [0, 3, 3, 3]


def test_sam_counts_and_classes():
    fs = make_feature_set("sam_gc", CFG, P)
    peds = [((0.5, 0.0), (-1.0, 0.0)), ((0.6, 0.1), (-1.0, 0.0)), ((-1.0, 0.0), (0.0, 0.0))]
    f = fs(obs_of(speed=0.0, peds=peds))[0]
    front = f[0:7]
    assert front[0] == 2                                # two pedestrians in inner front sector
    assert front[1:4].tolist() == [0, 0, 1]             # mean relative velocity points back: > 135 deg
    assert front[4:7].tolist() == [0, 0, 1]             # 1 m/s -> fast
    back_outer = f[7 * (4 + 3): 7 * (4 + 3) + 7]        # outer ring sector 3 of 6 is behind
    assert back_outer[0] == 1 and back_outer[4] == 1    # standing: slow
    assert f[70] == 3


def test_vasquez_f1_and_f3():
    f1 = make_feature_set("vasquez_f1_gc", CFG, P)
    peds = [((0.5, 0.0), (-1.0, 0.0)), ((0.0, 0.8), (1.0, 0.0)), ((-0.7, 0.0), (0.0, 0.0))]
    f = f1(obs_of(speed=0.0, peds=peds))[0]
    assert f[0:3].tolist() == [0, 1, 0]                 # 3 pedestrians -> 2..4
    assert f[3:6].tolist() == [0, 0, 1]                 # towards: 1 m/s
    assert f[6:9].tolist() == [0, 0, 1]                 # crossing: 1 m/s
    assert f[9:12].tolist() == [1, 0, 0]                # same way: the standing one, relative speed 0 -> slow
    f3 = make_feature_set("vasquez_f3_gc", CFG, P)
    g = f3(obs_of(peds=[((0.4, 0.0), (0.0, 0.0)), ((0.0, 0.4), (0.0, 0.0)), ((3.0, 0.0), (0.0, 0.0))]))[0]
    assert g[0:3].tolist() == [0, 1, 1]                 # one side, one front, the far one too weak


def test_terminal_bits_are_canonical():
    o = obs_of(peds=[((0.5, 0.0), (-1.0, 0.0))])
    o_goal = Observation(**{**o.__dict__, "at_goal": np.ones(1, bool), "done": np.ones(1, bool)})
    phi = RISK(o_goal)
    v = with_terminal_bits(phi, o_goal)[0]
    assert v[:66].sum() == 0 and v[66] == 1 and v[67] == 0
    assert with_terminal_bits(RISK(o), o)[0, 66:].sum() == 0
    # features.terminal_features: last (the default) keeps the features where the episode ended.
    kept = with_terminal_bits(phi, o_goal, keep_features=True)[0]
    np.testing.assert_array_equal(kept[:66], phi[0])
    assert kept[66] == 1 and kept[67] == 0
