"""The compiled kernels (socialnav.env.kernels) give the bits of the numpy code they replaced, on real scenes.

Each kernel is compared with a numpy reference: the array form of the decision step (``_advance_arrays``,
which the step keeps for event rules that are not compiled), the neighbour gather + ``make_observation``, and
(below, as they were written in numpy before they were compiled) the risk levels of ``Pairs.of`` and the held
motion of one-frame steps.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from socialnav.config import EnvConfig, FeaturesConfig
from socialnav.env import kernels, replay
from socialnav.env.replay import EnvParams, make_observation, neighbours, reset, wrap_angle
from socialnav.features.core import (
    GOAL_ANGLE_EDGES,
    ORIENTATION_EDGES,
    Pairs,
    RiskEvents,
    RowTable,
    binned_count,
    distinct_index,
    goal_block,
    levels_one_hot,
    numpy_goal_block,
    observation_risk_levels,
    one_hot,
    sector,
)


class _Plain:
    """An event rule without ``compiled``: the decision step takes its array path (``_advance_arrays``)."""

    def __init__(self, rule: RiskEvents) -> None:
        self.rule = rule

    def __call__(self, scene, s, motion):
        return self.rule(scene, s, motion)


def _same(a, b, where: str) -> None:
    for x, y in zip(a, b):
        for f in fields(x):
            u, v = getattr(x, f.name), getattr(y, f.name)
            assert u.dtype == v.dtype and u.shape == v.shape, (where, f.name)
            assert np.array_equal(u, v), (where, f.name)


@pytest.fixture(scope="module")
def students003(real_scene_factory):
    return real_scene_factory("students003")


@pytest.mark.parametrize(("decide_on", "toc"), [("interval", True), ("any_change", True), ("new_high", False)])
def test_the_compiled_step_is_the_array_step(students003, decide_on, toc):
    params = EnvParams.from_config(EnvConfig(decide_on=decide_on), fps=students003.fps)
    rule = None if decide_on == "interval" else RiskEvents(decide_on, FeaturesConfig())
    plain = None if rule is None else _Plain(rule)
    rng = np.random.default_rng(5)
    s, _ = reset(students003, np.arange(students003.n_peds), params)
    ended = 0
    for d in range(60):
        a = rng.integers(0, 35, s.batch)
        motion = replay.held_motion(students003, s, a, params, params.control_every)
        new = replay._advance(students003, s, motion, params, toc, rule)
        old = replay._advance_arrays(students003, s, motion, params, toc, plain)
        _same(new, old, f"decision {d}")
        ended += int((new[0].done & ~s.done).sum())
        s = new[0]
    assert ended > 50 and s.contacts.sum() > 0


def _numpy_risk_levels(pairs: Pairs, cfg: FeaturesConfig) -> np.ndarray:
    """The risk levels as numpy computed them (``socialnav.features.core.risk_bins`` before it was compiled)."""
    outer = pairs.dist > cfg.r1
    bins = sector(pairs.theta, 8) + 8 * outer
    vn = np.sqrt(pairs.vx * pairs.vx + pairs.vy * pairs.vy)
    moving = vn > cfg.speed_eps
    inv = np.where(moving, 1.0 / np.where(moving, vn, 1.0), 0.0).astype(np.float32)
    agent_moving = (pairs.speed > cfg.speed_eps).astype(np.float32)[pairs.b]
    ox, oy = pairs.vx * inv - agent_moving, pairs.vy * inv
    px, py = -pairs.lx, -pairs.ly
    dot = px * ox + py * oy
    cross = np.abs(px * oy - py * ox)
    o_zero = (ox * ox + oy * oy) < cfg.speed_eps ** 2
    high = binned_count(pairs, bins, ~o_zero & (dot > 0) & (cross * pairs.dist < cfg.tau * dot), 16) > 0
    not_low = binned_count(pairs, bins, ~(~o_zero & (dot < 0)), 16) > 0
    return (2 - not_low.astype(np.int8) - high.astype(np.int8)).astype(np.int8)


def test_compiled_risk_levels_are_the_numpy_ones(students003):
    cfg = FeaturesConfig()
    rng = np.random.default_rng(1)
    cols = np.arange(students003.n_peds)
    for frame in (students003.first[cols], students003.first[cols] + 40):
        ped_pos, ped_vel, mask = neighbours(students003, frame, cols)
        pos = students003.positions[np.minimum(frame, students003.last[cols]), cols].astype(np.float64)
        pos += rng.normal(0, 0.3, pos.shape)
        heading, speed = rng.uniform(-np.pi, np.pi, cols.size), rng.choice([0.0, 0.005, 0.8, 1.4], cols.size)
        obs = make_observation(pos, heading, heading, speed, pos, ped_pos, ped_vel, mask)
        want = _numpy_risk_levels(Pairs.of(obs, cfg.r2), cfg)
        got = observation_risk_levels(obs, cfg)
        assert got.dtype == np.int8 and np.array_equal(got, want)
        assert (got == 0).any() and (got == 1).any()      # high and medium bins both met


def test_compiled_goal_block_is_the_numpy_one():
    # Random poses, plus goals and turns exactly on the bins' edges (where a rounding difference would show).
    rng = np.random.default_rng(7)
    n = 4000
    pos = rng.normal(0, 5, (n, 2))
    heading = rng.uniform(-np.pi, np.pi, n)
    edges = np.concatenate([GOAL_ANGLE_EDGES, -GOAL_ANGLE_EDGES, np.arange(-8, 9) * np.pi / 8, [np.pi, -np.pi]])
    psi = np.where(rng.random(n) < 0.5, rng.choice(edges, n), rng.uniform(-np.pi, np.pi, n))
    dist = rng.uniform(0.0, 10.0, n)
    goal = pos + dist[:, None] * np.stack([np.cos(heading + psi), np.sin(heading + psi)], axis=1)
    turn = np.where(rng.random(n) < 0.5, rng.choice(np.concatenate([ORIENTATION_EDGES, -ORIENTATION_EDGES]), n),
                    rng.uniform(-np.pi, np.pi, n))
    goal[:3] = pos[:3]                                   # the goal reached: arctan2(0, 0)
    obs = make_observation(pos, heading, heading - turn, np.zeros(n), goal, np.zeros((n, 1, 2), np.float32),
                           np.zeros((n, 1, 2), np.float32), np.zeros((n, 1), bool))
    got, want = goal_block(obs), numpy_goal_block(obs)
    assert got.dtype == np.uint8 and np.array_equal(got, want)
    assert (got.sum(axis=1) == 3).all() and got[:, 8:12].any(axis=0).all() and got[:, 12:].any(axis=0).all()


def test_levels_one_hot_is_the_numpy_one():
    levels = np.random.default_rng(8).integers(0, 3, (50, 16)).astype(np.int8)
    got = levels_one_hot(levels)
    assert got.dtype == np.uint8 and np.array_equal(got, one_hot(levels, 3).reshape(50, 48))
    assert np.array_equal(got.reshape(50, 16, 3).argmax(2), levels)


def test_distinct_rows_known_answer():
    x = np.array([[1, 0, 2], [0, 0, 0], [1, 0, 2], [0, 0, 1], [0, 0, 0], [1, 0, 2]], np.uint8)
    distinct, index = distinct_index(x)
    assert distinct.tolist() == [[1, 0, 2], [0, 0, 0], [0, 0, 1]] and index.tolist() == [0, 1, 0, 2, 1, 0]
    empty, empty_index = distinct_index(x[:0])
    assert empty.shape == (0, 3) and empty_index.size == 0
    # Many rows, few distinct ones, with hash-table collisions: exact, and in order of first occurrence.
    rng = np.random.default_rng(9)
    base = (rng.random((300, 66)) < 0.3).astype(np.uint8)
    rows = base[rng.integers(0, 300, 5000)]
    distinct, index = distinct_index(rows)
    assert np.array_equal(distinct[index], rows) and len(distinct) == len(np.unique(rows, axis=0))
    values, first = np.unique(index, return_index=True)
    assert np.array_equal(values, np.arange(len(distinct))) and np.all(np.diff(first) > 0)   # first-occurrence order


def test_a_row_table_keeps_its_indices_across_additions_and_growth():
    rng = np.random.default_rng(10)
    base = (rng.random((500, 20)) < 0.5).astype(np.uint8)
    table = RowTable(20, capacity=4)                    # grows several times
    seen: dict[bytes, int] = {}
    for _ in range(30):
        x = base[rng.integers(0, 500, 64)]
        before = table.count
        index = table.add(x)
        for row, i in zip(x, index):                     # a row's index never changes once given
            assert seen.setdefault(row.tobytes(), int(i)) == i
        assert np.array_equal(table.distinct[index], x) and table.count - before == len(seen) - before
    table.clear()
    assert table.count == 0 and table.add(base[:3]).tolist() == [0, 1, 2]
    with pytest.raises(ValueError, match=r"\[N, 20\]"):
        table.add(base[:, :5])


def test_compiled_observation_is_the_gather(students003):
    cols = np.arange(students003.n_peds)
    frame = np.concatenate([students003.first[cols][:-5], np.full(5, students003.n_frames + 3)])  # past the end too
    pos = np.random.default_rng(2).normal(0, 5, (cols.size, 2))
    want = make_observation(pos, np.zeros(cols.size), np.zeros(cols.size), np.zeros(cols.size), pos,
                            *neighbours(students003, frame, cols))
    got = kernels.observe(students003, frame, cols, pos)
    for name, value in zip(("ped_pos", "ped_vel", "ped_mask", "ped_rel", "ped_d2"), got):
        ref = getattr(want, name)
        assert value.dtype == ref.dtype and np.array_equal(value, ref), name


def _numpy_held_motion(scene, s, actions, params, frames):
    """The held motion as numpy computed it: one-frame updates, the keep action's fixed point as a cumulative sum."""
    lo, hi = np.array(scene.bounds[:2]), np.array(scene.bounds[2:])
    table, keep = params.actions, params.actions.keep

    def one(h, v, p, a):
        h = wrap_angle(h + table.dh[a])
        v = np.clip(v + table.dv[a], 0.0, params.v_max)
        d = (v * params.dt)[:, None] * np.stack([np.cos(h), np.sin(h)], axis=1)
        return h, v, d, np.clip(p + d, lo, hi)

    h, v, d, p = one(s.heading, s.speed, s.pos, actions)
    h2, v2, _, _ = one(h, v, p, keep)
    if np.array_equal(h2, h) and np.array_equal(v2, v):
        steps = np.broadcast_to(d, (frames, *d.shape)).copy()
        steps[0] = p
        return np.clip(np.cumsum(steps, axis=0), lo, hi), np.broadcast_to(h, (frames, h.size)), v * params.dt
    pos, heading = [p], [h]
    for _ in range(frames - 1):
        h, v, _, p = one(h, v, p, keep)
        pos.append(p)
        heading.append(h)
    return np.stack(pos), np.stack(heading), None


def test_compiled_held_motion_is_the_numpy_one(students003):
    params = EnvParams.from_config(EnvConfig(), fps=students003.fps)
    rng = np.random.default_rng(4)
    s, _ = reset(students003, np.arange(students003.n_peds), params)
    # Headings on the wrap (±π), agents pushed against the scene's bounds, standing still.
    s = replay.replace(s, heading=np.resize([np.pi, -np.pi, 0.0, 3.0], s.batch),
                       pos=np.where(rng.random((s.batch, 1)) < 0.2, np.array(students003.bounds[2:]), s.pos),
                       speed=np.resize([0.0, 1.0, 1.6], s.batch))
    for _ in range(3):
        a = rng.integers(0, 35, s.batch)
        motion = replay.held_motion(students003, s, a, params, params.control_every)
        pos, heading, stride = _numpy_held_motion(students003, s, a, params, params.control_every)
        assert np.array_equal(motion.pos, pos) and np.array_equal(motion.heading, heading)
        assert stride is None or np.array_equal(motion.stride, stride)
        s, _ = replay.step_decision(students003, s, a, params)


def test_a_warm_up_compiles_every_kernel():
    from socialnav.env.warm import warm

    warm()
    for name in ("_observe", "_held_motion", "_held_contacts", "_interval_events", "_advance", "_risk_levels",
                 "_table_add", "_goal_features", "_levels_one_hot", "_sample_rows"):
        assert len(getattr(kernels, name).signatures) == 1, name      # one signature each: the wrappers' types


def test_a_kernel_that_cannot_compile_stops_with_one_line(monkeypatch):
    import numba.core.errors

    def broken(*args):
        raise numba.core.errors.TypingError("Failed in nopython mode pipeline (step: nopython frontend)\nmore")

    monkeypatch.setattr(kernels, "_risk_levels", broken)
    obs = np.zeros((1, 1, 2), np.float32)
    with pytest.raises(kernels.KernelError) as err:
        kernels.risk_levels(obs, obs, np.zeros((1, 1), np.float32), np.zeros(1), np.zeros(1), 1.35, (0.45,) * 5)
    message = str(err.value)
    assert "\n" not in message and "risk_levels: numba could not compile it (Failed in nopython mode" in message


def test_an_interrupt_inside_a_kernel_is_raised_as_itself(monkeypatch):
    # CPython reports a signal handler's exception raised during a compiled call as nested SystemErrors.
    def interrupted(*args):
        try:
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt as ki:
                raise SystemError("<function _numba_unpickle> returned a result with an exception set") from ki
        except SystemError as inner:
            raise SystemError("CPUDispatcher(<function _observe>) returned a result with an exception set") from inner

    monkeypatch.setattr(kernels, "_risk_levels", interrupted)
    obs = np.zeros((1, 1, 2), np.float32)
    with pytest.raises(KeyboardInterrupt):
        kernels.risk_levels(obs, obs, np.zeros((1, 1), np.float32), np.zeros(1), np.zeros(1), 1.35, (0.45,) * 5)
