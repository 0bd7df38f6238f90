"""Compiled loops of the decision step (numba): one episode at a time instead of array operations over all.

A decision of k frames moves an agent through k frames and touches a handful of the K pedestrians on screen.
In numpy that was some hundred array operations per decision on ``[B, K]`` and ``[M, k]`` arrays, whose fixed
cost dominated a lock-step batch of a few hundred episodes and, in a greedy rollout's tail of a few long
episodes, everything. Here each episode is one pass: its held motion, the pedestrians that can reach it, the
event rule, its first terminal frame and its observation there.

The loops do what the numpy code did, in the same precision, operation by operation (float32 offsets and
squared distances, the thresholds cast to float32 as numpy casts a Python float, the same libm ``cos``,
``sin``, ``atan2`` and ``fmod``), with no ``fastmath``: IEEE arithmetic, no reassociation, no fused
multiply-adds. They give the numpy code's bits (``tests/env/test_kernels.py`` checks them against it on real
scenes) on every processor. The candidate tests (who can come within reach at all) are conservative bounds
with a margin: they decide how much work is done, never a result.

The public functions are typed wrappers: each coerces its arrays to one dtype and layout, so every kernel has
one compiled signature, which ``make setup`` compiles into numba's on-disk cache (``python -m
socialnav.env.warm``, 10–20 s) and every later process loads in milliseconds. The cache lives outside
the source tree (``NUMBA_CACHE_DIR``, by default ``~/.cache/socialnav/numba``: set by ``import socialnav``), as
DVC hashes ``socialnav/env`` as a stage dependency, keyed by the source and the processor. If numba is missing
or cannot compile a kernel, the run stops with :class:`KernelError`, one line: there is no fallback that could
give other numbers.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable
from typing import TYPE_CHECKING, Literal, TypedDict

import numpy as np
import numpy.typing as npt

from socialnav.errors import InputError

if TYPE_CHECKING:
    from socialnav.data.scene import Scene


class KernelError(InputError):
    """numba is missing or could not compile a kernel: the run stops (there is no fallback with other bytes)."""


try:
    import numba
    import numba.core.errors
except ImportError as e:   # pragma: no cover - numba is a dependency of the package
    raise KernelError(f"socialnav's compiled kernels need numba ({e}); run `make setup`") from None


class _JitOptions(TypedDict, total=False):
    """The keyword arguments given to ``numba.njit`` (typed, so mypy checks them against numba's signature)."""

    cache: bool
    nogil: bool
    boundscheck: bool
    inline: Literal["never", "always"]


_JIT: _JitOptions = {"cache": True, "nogil": True, "boundscheck": False}
# Helpers called once per episode are inlined: a call between compiled functions passes every array as a
# reference-counted struct, which costs more than a helper's own work.
_INLINE: _JitOptions = {**_JIT, "inline": "always"}


@numba.njit(**_INLINE)
def _risk_pair(lx, ly, dist, vx, vy, agent_moving, r1, tau, eps, eps2, width):
    """One pair's risk bin (0 … 15) and level bits (high, not low), in float32: the rule of
    ``socialnav.features.core.observation_risk_levels``."""
    theta = np.arctan2(ly, lx)
    sec = np.int64(np.floor((theta + width / np.float32(2)) / width)) % 8
    b = sec + (8 if dist > r1 else 0)
    vn = np.sqrt(vx * vx + vy * vy)
    inv = np.float32(1) / vn if vn > eps else np.float32(0)
    ox = vx * inv - agent_moving
    oy = vy * inv
    px, py = -lx, -ly
    dot = px * ox + py * oy
    cross = abs(px * oy - py * ox)
    o_zero = (ox * ox + oy * oy) < eps2
    high = (not o_zero) and dot > 0 and cross * dist < tau * dot
    low = (not o_zero) and dot < 0
    return b, high, not low


@numba.njit(**_JIT)
def _risk_levels(rel, vel, d2, heading, speed, r2sq, r1, tau, eps, eps2, width):
    """``[B, 16]`` int8 risk level of each bin of every pedestrian within r2 (``d2 <= r2sq``) of an observation's
    ``[B, K]`` arrays: each pair in the agent's frame (``Pairs.build``), its bin and level (:func:`_risk_pair`), the
    highest of a bin's pairs."""
    B, K = d2.shape
    levels = np.full((B, 16), np.int8(2))
    for e in range(B):
        c = np.float32(np.cos(heading[e]))
        s = np.float32(np.sin(heading[e]))
        agent_moving = np.float32(1) if np.float32(speed[e]) > eps else np.float32(0)
        for k in range(K):
            if not d2[e, k] <= r2sq:
                continue
            dx, dy = rel[e, k, 0], rel[e, k, 1]
            wx, wy = vel[e, k, 0], vel[e, k, 1]
            b, high, mid = _risk_pair(dx * c + dy * s, dy * c - dx * s, np.sqrt(d2[e, k]), wx * c + wy * s,
                                      wy * c - wx * s, agent_moving, r1, tau, eps, eps2, width)
            if high:
                levels[e, b] = 0
            elif mid and levels[e, b] == 2:
                levels[e, b] = 1
    return levels


@numba.njit(**_INLINE)
def _wrap(a):
    """``socialnav.env.replay.wrap_angle`` of one float64: numpy's ``mod`` (fmod, then the divisor's sign)."""
    two_pi = 2 * np.pi
    x = a + np.pi
    w = np.fmod(x, two_pi)
    if w != 0:
        if (w < 0) != (two_pi < 0):
            w += two_pi
    else:
        w = 0.0
    w = w - np.pi
    return np.pi if w == -np.pi else w


@numba.njit(**_JIT)
def _held_motion(pos, heading, speed, actions, dh, dv, keep, v_max, dt, lo, hi, k):
    """``actions`` at the first frame, then ``keep`` for k − 1 frames: ``pos [k, B, 2]``, ``heading, speed [k, B]``
    (frames f + 1 … f + k) and ``stride [B]``, as ``socialnav.env.replay._held_motion`` computes them frame after
    frame (h ← wrap(h + Δh), v ← clip(v + Δv, 0, v_max), p ← clip(p + v·dt·(cos h, sin h)))."""
    B = pos.shape[0]
    out_pos = np.empty((k, B, 2))
    out_h = np.empty((k, B))
    out_v = np.empty((k, B))
    stride = np.empty(B)
    for b in range(B):
        h, v, px, py = heading[b], speed[b], pos[b, 0], pos[b, 1]
        a = actions[b]
        for j in range(k):
            h = _wrap(h + dh[a])
            v = min(max(v + dv[a], 0.0), v_max)
            step = v * dt
            px = min(max(px + step * np.cos(h), lo[0]), hi[0])
            py = min(max(py + step * np.sin(h), lo[1]), hi[1])
            out_pos[j, b, 0], out_pos[j, b, 1], out_h[j, b], out_v[j, b] = px, py, h, v
            if j == 0:
                stride[b] = step
            a = keep
    return out_pos, out_h, out_v, stride


@numba.njit(**_INLINE)
def _observe_row(b, fr, own, px64, py64, slots_padded, frame_pos, frame_vel, ped_pos, ped_vel, mask, rel, d2):
    """Row ``b`` of :func:`observe` at scene frame ``fr`` for an agent at (px64, py64) replacing column ``own``."""
    K = slots_padded.shape[1]
    px, py = np.float32(px64), np.float32(py64)
    inf = np.float32(np.inf)
    for k in range(K):
        c = slots_padded[fr, k]
        if c < 0:
            ped_pos[b, k, 0], ped_pos[b, k, 1] = np.float32(0), np.float32(0)
            ped_vel[b, k, 0], ped_vel[b, k, 1] = np.float32(0), np.float32(0)
            rel[b, k, 0], rel[b, k, 1] = np.float32(0) - px, np.float32(0) - py
            mask[b, k] = False
            d2[b, k] = inf
            continue
        x, y = frame_pos[fr, k, 0], frame_pos[fr, k, 1]
        ped_pos[b, k, 0], ped_pos[b, k, 1] = x, y
        ped_vel[b, k, 0], ped_vel[b, k, 1] = frame_vel[fr, k, 0], frame_vel[fr, k, 1]
        rx, ry = x - px, y - py
        rel[b, k, 0], rel[b, k, 1] = rx, ry
        real = c != own
        mask[b, k] = real
        d2[b, k] = rx * rx + ry * ry if real else inf


@numba.njit(**_INLINE)
def _candidates(fr, own, x, y, reach, m, f0, slots_padded, frame_pos, frame_step_max, order, order_frame, at_last,
                first, last, step_max, offsets, span_pos, margin, cand):
    """Fill ``cand`` with the pedestrians (but ``own``) that may come within ``reach`` of the point (x, y) within m
    frames, and return how many: those on screen at scene row ``fr`` closer than ``reach`` + m·(their largest
    step), in float32 as numpy tests them, and those whose first (or, ``at_last``, last) frame lies in
    f0 + 1 … f0 + m (one run of ``order``, the columns sorted by that frame, ``order_frame``) whose position then
    is closer than that plus ``margin``. A conservative test: it decides the work, never a result."""
    K = slots_padded.shape[1]
    fm = np.float32(m)
    reach32 = np.float32(reach)
    x32, y32 = np.float32(x), np.float32(y)
    nc = 0
    for slot in range(K):
        c = slots_padded[fr, slot]
        if c < 0:                               # a frame's pedestrians fill its first slots: the rest is padding
            break
        if c == own:
            continue
        dx = frame_pos[fr, slot, 0] - x32
        dy = frame_pos[fr, slot, 1] - y32
        bound = reach32 + fm * frame_step_max[fr, slot]
        if dx * dx + dy * dy < bound * bound:
            cand[nc] = c
            nc += 1
    lo = np.searchsorted(order_frame, f0 + 1, side="left")
    hi = np.searchsorted(order_frame, f0 + m, side="right")
    for q in range(lo, hi):
        g = order[q]
        if g == own:
            continue
        cell = offsets[g] + (last[g] - first[g] if at_last else 0)
        ex = np.float64(span_pos[cell, 0]) - x
        ey = np.float64(span_pos[cell, 1]) - y
        if np.sqrt(ex * ex + ey * ey) < reach + m * step_max[g] + margin:
            cand[nc] = g
            nc += 1
    return nc


@numba.njit(**_INLINE)
def _episode_contacts(f0, own, stride, mpos, b, n_frames, slots_padded, frame_pos, frame_step_max, first, last,
                      by_last, last_sorted, step_max, offsets, span_pos, r, margin, cand, early):
    """``early[j]`` (j = 1 … k − 1): episode ``b``'s agent overlaps a pedestrian at held frame f + j (the held
    contacts of :func:`held_contacts`, for one episode whose motion is ``mpos[:, b]``)."""
    k = mpos.shape[0]
    m = k - 1
    rr = np.float32(r * r)
    for j in range(k):
        early[j] = False
    # Who can be reached: seen from the agent's position at f + k, those on screen then and those who leave inside.
    nc = _candidates(min(f0 + k, n_frames), own, mpos[k - 1, b, 0], mpos[k - 1, b, 1], m * stride + r + margin, m,
                     f0, slots_padded, frame_pos, frame_step_max, by_last, last_sorted, True, first, last, step_max,
                     offsets, span_pos, margin, cand)
    for q in range(nc):
        c = cand[q]
        for j in range(1, k):
            at = f0 + j
            if at < first[c] or at > last[c] or early[j]:
                continue
            cell = offsets[c] + (at - first[c])
            rx = span_pos[cell, 0] - np.float32(mpos[j - 1, b, 0])
            ry = span_pos[cell, 1] - np.float32(mpos[j - 1, b, 1])
            if rx * rx + ry * ry < rr:
                early[j] = True


@numba.njit(**_JIT)
def _episode_events(f0, own, p0x, p0y, h0, v0, stride, mpos, mheading, mspeed, b, n_frames, slots_padded,
                    frame_pos, frame_step_max, first, by_first, first_sorted, last, step_max, offsets, span_pos,
                    span_vel, r2, margin, new_high, r1, tau, eps, eps2, width, cand, levels, fired, first_only):
    """``fired[j]`` (j = 1 … k − 1): the event rule at held frame f + j of episode ``b``, whose agent is at
    (p0x, p0y) with heading h0 and speed v0 at f, and at row j − 1 of the motion at f + j; ``first_only``: up to
    its first event (the frame a decision stops at; later ones are left False).

    Every pedestrian within r2 of the agent at one of the frames f … f + k − 1 is a pair of ``Pairs.build`` whose
    bin and level are :func:`_risk_pair`'s; a bin takes its pairs' highest level, and a held
    frame fires where its levels differ from the decision's (``RiskEvents.fires``). A pedestrian d away at f,
    or at its first frame, is farther than r2 all along when d ≥ r2 + (k − 1)·(its largest one-frame step + the
    agent's): only the others are read."""
    k = mpos.shape[0]
    m = k - 1
    rr = np.float32(r2 * r2)
    for j in range(k):
        fired[j] = False
        for q in range(16):
            levels[j, q] = 2
    # Who can come within r2: seen from the agent's position at f, those on screen then and those who enter inside.
    nc = _candidates(min(f0, n_frames), own, p0x, p0y, r2 + m * stride + margin, m, f0, slots_padded, frame_pos,
                     frame_step_max, by_first, first_sorted, False, first, last, step_max, offsets, span_pos, margin,
                     cand)
    if nc == 0:
        return
    h_last = np.nan
    cs = sn = np.float32(0)
    for j in range(k):
        at = f0 + j
        if j == 0:
            ax, ay, h, v = np.float32(p0x), np.float32(p0y), h0, v0
        else:
            ax, ay = np.float32(mpos[j - 1, b, 0]), np.float32(mpos[j - 1, b, 1])
            h, v = mheading[j - 1, b], mspeed[j - 1, b]
        moving = np.float32(1) if np.float32(v) > eps else np.float32(0)
        for q in range(nc):
            c = cand[q]
            if at < first[c] or at > last[c]:
                continue
            cell = offsets[c] + (at - first[c])
            rx = span_pos[cell, 0] - ax
            ry = span_pos[cell, 1] - ay
            dd = rx * rx + ry * ry
            if dd <= rr:
                if h != h_last:
                    cs = np.float32(np.cos(h))
                    sn = np.float32(np.sin(h))
                    h_last = h
                wx, wy = span_vel[cell, 0], span_vel[cell, 1]
                bn, high, mid = _risk_pair(rx * cs + ry * sn, ry * cs - rx * sn, np.sqrt(dd), wx * cs + wy * sn,
                                           wy * cs - wx * sn, moving, r1, tau, eps, eps2, width)
                if high:
                    levels[j, bn] = 0
                elif mid and levels[j, bn] == 2:
                    levels[j, bn] = 1
        if j > 0:
            for q in range(16):
                now, then = levels[j, q], levels[0, q]
                if (now == 0 and then != 0) if new_high else now != then:
                    fired[j] = True
                    if first_only:
                        return       # the decision ends at its first event: later frames are never read
                    break


@numba.njit(**_JIT)
def _advance(col, frame, t, horizon, pos, heading, speed, goal, done, reason, at_goal, collided, in_contact, contacts,
            ever_collided, mpos, mheading, mspeed, stride, goal_r2, r_contact, toc, events, new_high, r2, r1, tau, eps,
            eps2, width, margin, n_frames, slots_padded, frame_pos, frame_vel, frame_step_max, first, last, by_first,
            first_sorted, by_last, last_sorted, step_max, offsets, span_pos, span_vel):
    """One decision of every episode over its held motion ``mpos [k, B, 2]``, ``mheading, mspeed [k, B]``,
    ``stride [B]``: ``socialnav.env.replay._advance`` (see there) one episode at a time, each stopped at its first
    terminal or event frame, its observation read there only. Returns the new state's changed fields and the
    observation's pedestrian arrays."""
    k, B = mheading.shape
    K = slots_padded.shape[1]
    o_frame, o_t = frame.copy(), t.copy()
    o_pos, o_heading, o_speed = pos.copy(), heading.copy(), speed.copy()
    o_done, o_reason, o_at_goal, o_collided = done.copy(), reason.copy(), at_goal.copy(), collided.copy()
    o_in_contact, o_contacts, o_ever = in_contact.copy(), contacts.copy(), ever_collided.copy()
    ped_pos = np.empty((B, K, 2), np.float32)
    ped_vel = np.empty((B, K, 2), np.float32)
    rel = np.empty((B, K, 2), np.float32)
    mask = np.empty((B, K), np.bool_)
    d2 = np.empty((B, K), np.float32)
    cand = np.empty(K + first.shape[0], np.int64)
    early = np.zeros(k, np.bool_)
    fired = np.zeros(k, np.bool_)
    levels = np.empty((k, 16), np.int8)
    rr = np.float32(r_contact * r_contact)
    for b in range(B):
        f0, own = frame[b], col[b]
        if done[b]:
            _observe_row(b, min(f0, n_frames), own, pos[b, 0], pos[b, 1], slots_padded, frame_pos, frame_vel,
                         ped_pos, ped_vel, mask, rel, d2)
            continue
        if k > 1:
            _episode_contacts(f0, own, stride[b], mpos, b, n_frames, slots_padded, frame_pos, frame_step_max, first,
                              last, by_last, last_sorted, step_max, offsets, span_pos, r_contact, margin, cand, early)
            if events:
                _episode_events(f0, own, pos[b, 0], pos[b, 1], heading[b], speed[b], stride[b], mpos, mheading,
                                mspeed, b, n_frames, slots_padded, frame_pos, frame_step_max, first, by_first,
                                first_sorted, last, step_max, offsets, span_pos, span_vel, r2, margin, new_high, r1,
                                tau, eps, eps2, width, cand, levels, fired, True)
        end = k
        for j in range(1, k):
            gx, gy = mpos[j - 1, b, 0] - goal[b, 0], mpos[j - 1, b, 1] - goal[b, 1]
            if (gx * gx + gy * gy <= goal_r2 or t[b] + j >= horizon[b] or (toc and early[j])
                    or (events and fired[j])):
                end = j
                break
        px, py = mpos[end - 1, b, 0], mpos[end - 1, b, 1]
        o_pos[b, 0], o_pos[b, 1] = px, py
        o_heading[b], o_speed[b] = mheading[end - 1, b], mspeed[end - 1, b]
        o_frame[b], o_t[b] = f0 + end, t[b] + end
        _observe_row(b, min(f0 + end, n_frames), own, px, py, slots_padded, frame_pos, frame_vel, ped_pos, ped_vel,
                     mask, rel, d2)
        contact = False
        for q in range(K):
            if d2[b, q] < rr:
                contact = True
                break
        gx, gy = px - goal[b, 0], py - goal[b, 1]
        reached = gx * gx + gy * gy <= goal_r2
        hit = contact and toc
        goal_now = reached and not hit
        truncated = not hit and not goal_now and o_t[b] >= horizon[b]
        # Contact events (rising edges) over the held frames moved through, then the last one.
        before = in_contact[b]
        starts = 0
        touched = False
        for j in range(1, end):
            if early[j] and not before:
                starts += 1
            before = early[j]
            touched = touched or early[j]
        if contact and not before:
            starts += 1
        if goal_now:
            o_reason[b] = 1
        elif hit:
            o_reason[b] = 2
        elif truncated:
            o_reason[b] = 3
        o_done[b] = hit or goal_now or truncated
        o_at_goal[b] = goal_now
        o_collided[b] = hit
        o_in_contact[b] = contact
        o_contacts[b] = contacts[b] + starts
        o_ever[b] = ever_collided[b] or contact or touched
    return (o_frame, o_t, o_pos, o_heading, o_speed, o_done, o_reason, o_at_goal, o_collided, o_in_contact,
            o_contacts, o_ever, ped_pos, ped_vel, mask, rel, d2)


@numba.njit(**_JIT)
def _observe(frame, col, pos, n_frames, slots_padded, frame_pos, frame_vel):
    B = frame.shape[0]
    K = slots_padded.shape[1]
    ped_pos = np.empty((B, K, 2), np.float32)
    ped_vel = np.empty((B, K, 2), np.float32)
    rel = np.empty((B, K, 2), np.float32)
    mask = np.empty((B, K), np.bool_)
    d2 = np.empty((B, K), np.float32)
    for b in range(B):
        _observe_row(b, min(frame[b], n_frames), col[b], pos[b, 0], pos[b, 1], slots_padded, frame_pos, frame_vel,
                     ped_pos, ped_vel, mask, rel, d2)
    return ped_pos, ped_vel, mask, rel, d2


@numba.njit(**_JIT)
def _held_contacts(idx, f0, col, stride, mpos, n_frames, slots_padded, frame_pos, frame_step_max, first, last, by_last,
                   last_sorted, step_max, offsets, span_pos, r, margin, batch):
    k = mpos.shape[0]
    contact = np.zeros((k - 1, batch), np.bool_)
    cand = np.empty(slots_padded.shape[1] + first.shape[0], np.int64)
    early = np.zeros(k, np.bool_)
    for i in range(idx.shape[0]):
        _episode_contacts(f0[i], col[i], stride[i], mpos, idx[i], n_frames, slots_padded, frame_pos, frame_step_max,
                          first, last, by_last, last_sorted, step_max, offsets, span_pos, r, margin, cand, early)
        for j in range(1, k):
            contact[j - 1, idx[i]] = early[j]
    return contact


@numba.njit(**_JIT)
def _interval_events(idx, f0, col, p0, h0, v0, stride, mpos, mheading, mspeed, n_frames, slots_padded, frame_pos,
                     frame_step_max, first, by_first, first_sorted, last, step_max, offsets, span_pos, span_vel, r2,
                     margin, batch, new_high, r1, tau, eps, eps2, width):
    k = mpos.shape[0]
    fired = np.zeros((k - 1, batch), np.bool_)
    cand = np.empty(slots_padded.shape[1] + first.shape[0], np.int64)
    levels = np.empty((k, 16), np.int8)
    one = np.zeros(k, np.bool_)
    for i in range(idx.shape[0]):
        _episode_events(f0[i], col[i], p0[i, 0], p0[i, 1], h0[i], v0[i], stride[i], mpos, mheading, mspeed, idx[i],
                        n_frames, slots_padded, frame_pos, frame_step_max, first, by_first, first_sorted, last,
                        step_max, offsets, span_pos, span_vel, r2, margin, new_high, r1, tau, eps, eps2, width, cand,
                        levels, one, False)
        for j in range(1, k):
            fired[j - 1, idx[i]] = one[j]
    return fired


@numba.njit(**_INLINE)
def _count_at_most(edges, x):
    """How many of the sorted ``edges`` are <= x: ``np.searchsorted(edges, x, side="right")``."""
    n = 0
    for e in edges:
        if e <= x:
            n += 1
    return n


@numba.njit(**_JIT)
def _goal_features(pos, goal, heading, prev_heading, angle_edges, turn_edges, width):
    """``[B, 18]`` uint8 goal block (``socialnav.features.core.goal_block``'s numpy form, operation by operation):
    the goal's sector of 8 one-hot, its angle bin of ``angle_edges`` one-hot and the turn's bin of ``turn_edges``
    one-hot, all relative to the heading."""
    B = pos.shape[0]
    out = np.zeros((B, 18), np.uint8)
    for b in range(B):
        psi = _wrap(np.arctan2(goal[b, 1] - pos[b, 1], goal[b, 0] - pos[b, 0]) - heading[b])
        out[b, np.int64(np.floor((psi + width / 2) / width)) % 8] = 1
        out[b, 8 + _count_at_most(angle_edges, abs(psi))] = 1
        out[b, 12 + _count_at_most(turn_edges, abs(_wrap(heading[b] - prev_heading[b])))] = 1
    return out


@numba.njit(**_JIT)
def _levels_one_hot(levels):
    """``[B, 48]`` uint8: each of the 16 bins' level (0 high, 1 medium, 2 low) one-hot."""
    B = levels.shape[0]
    out = np.zeros((B, 48), np.uint8)
    for b in range(B):
        for q in range(16):
            out[b, 3 * q + levels[b, q]] = 1
    return out


@numba.njit(**_JIT)
def _sample_rows(cdf, index, u):
    """``[N]`` int64: row i's action drawn by inverse CDF from the cumulative distribution ``cdf[index[i]]`` (``[U, A]``
    float64, unnormalised) with its uniform ``u[i]``: the number of CDF entries below ``u[i]`` times the total, at
    most A − 1."""
    A = cdf.shape[1]
    n = index.shape[0]
    out = np.empty(n, np.int64)
    for i in range(n):
        r = index[i]
        target = u[i] * cdf[r, A - 1]
        c = 0
        for a in range(A):
            if cdf[r, a] < target:
                c += 1
        out[i] = min(c, A - 1)
    return out


@numba.njit(**_JIT)
def _table_add(x, rows, table, count):
    """Add the rows of a uint8 ``[N, D]`` array to a table of distinct rows: ``rows [cap, D]`` (the first ``count``
    in use; cap ≥ count + N) and ``table [size]`` (a power of two ≥ 2 · cap; -1 empty, else an index into rows), an
    open-addressing table of the rows' FNV-1a hashes. A hash only picks the slot to look in; rows are compared
    byte for byte, so the result is exact. Returns each row's index into ``rows`` (``[N]`` int64) and the new
    count: a row not seen before is appended, so indices follow the order of first occurrence."""
    n, d = x.shape
    mask = table.shape[0] - 1
    index = np.empty(n, np.int64)
    for i in range(n):
        h = np.uint64(14695981039346656037)
        for j in range(d):
            h = (h ^ np.uint64(x[i, j])) * np.uint64(1099511628211)
        # FNV's low bits, which pick the slot, mix poorly over bytes of 0 and 1: fold the high bits in.
        h ^= h >> np.uint64(33)
        h *= np.uint64(0xFF51AFD7ED558CCD)
        h ^= h >> np.uint64(33)
        slot = np.int64(h & np.uint64(mask))
        while True:
            g = table[slot]
            if g < 0:
                for j in range(d):
                    rows[count, j] = x[i, j]
                table[slot] = count
                index[i] = count
                count += 1
                break
            same = True
            for j in range(d):
                if rows[g, j] != x[i, j]:
                    same = False
                    break
            if same:
                index[i] = g
                break
            slot = (slot + 1) & mask
    return index, count


# ----------------------------------------------------------------------------------------- typed wrappers
# Each coerces its arguments to the one dtype and layout its kernel is compiled for (no copy when they already are).
def _guarded(fn: Callable) -> Callable:
    """``fn``, with a kernel that numba cannot compile (or load) reported as one line: :class:`KernelError`."""

    @functools.wraps(fn)
    def call(*args: object, **kwargs: object) -> object:
        try:
            return fn(*args, **kwargs)
        except SystemError as e:
            # A signal whose handler raised (Ctrl-C's KeyboardInterrupt, the stages' SIGTERM) while a kernel ran is
            # reported by CPython as a SystemError around it, or around another such SystemError (numba's
            # dispatcher calls back into Python): raise what the handler raised.
            cause: BaseException = e
            while isinstance(cause, SystemError) and "exception set" in str(cause):
                inner = cause.__cause__ or cause.__context__
                if inner is None:
                    break
                cause = inner
            if cause is not e:
                raise cause from None
            raise
        except numba.core.errors.NumbaError as e:
            text = re.sub(r"\x1b\[[0-9;]*m", "", str(e)).strip()    # numba colours its messages
            first = text.splitlines()[0] if text else type(e).__name__
            raise KernelError(f"socialnav.env.kernels.{fn.__name__}: numba could not compile it ({first}); "
                              "run `make setup` (numba==0.68.1) and report it if it persists") from None

    return call


def _i64(a: npt.ArrayLike) -> np.ndarray:
    return np.ascontiguousarray(a, np.int64)


def _f64(a: npt.ArrayLike) -> np.ndarray:
    return np.ascontiguousarray(a, np.float64)


def _f32(a: npt.ArrayLike) -> np.ndarray:
    return np.ascontiguousarray(a, np.float32)


def _b(a: npt.ArrayLike) -> np.ndarray:
    return np.ascontiguousarray(a, np.bool_)


def _frames(scene: Scene) -> tuple:
    """The scene's per-frame arrays (``n_frames``, slots, positions, velocities, largest steps)."""
    return (int(scene.n_frames), scene.frame_slots_padded, scene.frame_pos, scene.frame_vel, scene.frame_step_max)


def _spans(scene: Scene) -> tuple:
    """The scene's per-pedestrian arrays: spans, the orders by first and last frame, largest steps, span rows."""
    return (scene.first, scene.last, scene.by_first, scene.first_sorted, scene.by_last, scene.last_sorted,
            scene.step_max, scene.span_offsets, scene.span_positions, scene.span_velocities)


@_guarded
def observe(scene: Scene, frame: np.ndarray, col: np.ndarray, pos: np.ndarray) -> tuple:
    """Everyone on screen at each episode's ``frame`` (clamped to the appended empty frame) but its own pedestrian
    ``col``, seen from ``pos [B, 2]``: ``ped_pos, ped_vel [B, K, 2]``, ``mask [B, K]``, ``ped_rel [B, K, 2]``,
    ``ped_d2 [B, K]`` (inf where not a real pedestrian), as ``neighbours`` and ``make_observation`` give them."""
    n, slots, fpos, fvel, _ = _frames(scene)
    return _observe(_i64(frame), _i64(col), _f64(pos), n, slots, fpos, fvel)


@_guarded
def held_motion(pos: np.ndarray, heading: np.ndarray, speed: np.ndarray, actions: np.ndarray, dh: np.ndarray,
                dv: np.ndarray, keep: int, v_max: float, dt: float, bounds: tuple, k: int) -> tuple:
    """``actions`` at the first frame, then ``keep`` for k − 1 frames: ``pos [k, B, 2]``, ``heading, speed [k, B]``
    and ``stride [B]`` (h ← wrap(h + Δh), v ← clip(v + Δv, 0, v_max), p ← clip(p + v·dt·(cos h, sin h)) to
    ``bounds`` = (xmin, ymin, xmax, ymax), frame after frame)."""
    return _held_motion(_f64(pos), _f64(heading), _f64(speed), _i64(actions), _f64(dh), _f64(dv), int(keep),
                        float(v_max), float(dt), _f64(bounds[:2]), _f64(bounds[2:]), int(k))


@_guarded
def held_contacts(scene: Scene, idx: np.ndarray, frame: np.ndarray, col: np.ndarray, stride: np.ndarray,
                  mpos: np.ndarray, r: float, margin: float, batch: int) -> np.ndarray:
    """``[k − 1, batch]`` bool: episode ``idx[i]`` (at ``frame[i]``, replacing ``col[i]``, no step longer than
    ``stride[i]``) overlaps a pedestrian (centres closer than ``r``) at held frame f + j, its motion
    ``mpos [k, batch, 2]`` at f + 1 … f + k."""
    n, slots, fpos, _, fstep = _frames(scene)
    first, last, _, _, by_last, last_sorted, step_max, offsets, span_pos, _ = _spans(scene)
    return _held_contacts(_i64(idx), _i64(frame), _i64(col), _f64(stride), _f64(mpos), n, slots, fpos, fstep, first,
                          last, by_last, last_sorted, step_max, offsets, span_pos, float(r), float(margin), int(batch))


@_guarded
def interval_events(scene: Scene, idx: np.ndarray, frame: np.ndarray, col: np.ndarray, pos: np.ndarray,
                    heading: np.ndarray, speed: np.ndarray, stride: np.ndarray, mpos: np.ndarray,
                    mheading: np.ndarray, mspeed: np.ndarray, rule: tuple, margin: float, batch: int) -> np.ndarray:
    """``[k − 1, batch]`` bool: the event rule ``rule`` (``RiskEvents.compiled``) at every held frame of the
    episodes ``idx``, which are at ``frame``, ``pos``, ``heading``, ``speed`` ``[n]`` at the decision and at row
    j − 1 of the motion ``mpos [k, batch, 2]``, ``mheading, mspeed [k, batch]`` at f + j."""
    n, slots, fpos, _, fstep = _frames(scene)
    first, last, by_first, first_sorted, _, _, step_max, offsets, span_pos, span_vel = _spans(scene)
    new_high, r2, *constants = rule
    return _interval_events(_i64(idx), _i64(frame), _i64(col), _f64(pos), _f64(heading), _f64(speed), _f64(stride),
                            _f64(mpos), _f64(mheading), _f64(mspeed), n, slots, fpos, fstep, first, by_first,
                            first_sorted, last, step_max, offsets, span_pos, span_vel, float(r2), float(margin),
                            int(batch), bool(new_high), *(np.float32(c) for c in constants))


NO_RULE = (False, 0.0, *(np.float32(0),) * 5)   # advance's rule when no event ends a decision


@_guarded
def advance(scene: Scene, state: tuple, motion: tuple, goal_r2: float, r_contact: float, terminate: bool,
            rule: tuple | None, margin: float) -> tuple:
    """One decision of every episode (``socialnav.env.replay._advance``'s semantics): ``state`` every field of an
    ``EnvState``, in its order, ``motion`` the held ``(pos [k, B, 2], heading [k, B], speed [k, B], stride [B])``,
    ``rule`` an event rule (``RiskEvents.compiled``) or None. Returns the new ``frame, t, pos, heading, speed, done,
    reason, at_goal, collided, in_contact, contacts, ever_collided`` and the observation's ``ped_pos, ped_vel,
    mask, ped_rel, ped_d2``."""
    (col, frame, t, horizon, pos, heading, _, speed, goal, done, reason, at_goal, collided, in_contact, contacts,
     ever) = state
    mpos, mheading, mspeed, stride = motion
    new_high, r2, *constants = NO_RULE if rule is None else rule
    r1, tau, eps, eps2, width = (np.float32(c) for c in constants)   # named: mypy counts the kernel's arguments
    n, slots, fpos, fvel, fstep = _frames(scene)
    return _advance(_i64(col), _i64(frame), _i64(t), _i64(horizon), _f64(pos), _f64(heading), _f64(speed), _f64(goal),
                    _b(done), np.ascontiguousarray(reason, np.int8), _b(at_goal), _b(collided), _b(in_contact),
                    _i64(contacts), _b(ever), _f64(mpos), _f64(mheading), _f64(mspeed), _f64(stride), float(goal_r2),
                    float(r_contact), bool(terminate), rule is not None, bool(new_high), float(r2),
                    r1, tau, eps, eps2, width, float(margin), n, slots, fpos, fvel, fstep, *_spans(scene))


@_guarded
def risk_levels(rel: np.ndarray, vel: np.ndarray, d2: np.ndarray, heading: np.ndarray, speed: np.ndarray,
                r2: float, constants: tuple) -> np.ndarray:
    """``[B, 16]`` int8 risk level (0 high, 1 medium, 2 low) of each bin of an observation's pedestrians within r2:
    ``rel, vel [B, K, 2]``, ``d2 [B, K]`` float32, ``heading, speed [B]``; ``constants`` those of
    ``socialnav.features.core.risk_constants``."""
    return _risk_levels(_f32(rel), _f32(vel), _f32(d2), _f64(heading), _f64(speed), np.float32(r2 * r2),
                        *(np.float32(c) for c in constants))


@_guarded
def table_add(x: np.ndarray, rows: np.ndarray, table: np.ndarray, count: int) -> tuple[np.ndarray, int]:
    """Add ``x``'s rows to the table of distinct ``rows`` (:func:`_table_add`): ``(index [N], new count)``."""
    index, count = _table_add(np.ascontiguousarray(x, np.uint8), rows, table, np.int64(count))
    return index, int(count)


@_guarded
def goal_features(pos: np.ndarray, goal: np.ndarray, heading: np.ndarray, prev_heading: np.ndarray,
                  angle_edges: np.ndarray, turn_edges: np.ndarray, width: float) -> np.ndarray:
    """``[B, 18]`` uint8 goal block of agents at ``pos`` heading ``heading`` (``prev_heading`` at the decision
    before) towards ``goal`` (:func:`_goal_features`)."""
    return _goal_features(_f64(pos), _f64(goal), _f64(heading), _f64(prev_heading), _f64(angle_edges),
                          _f64(turn_edges), float(width))


@_guarded
def levels_one_hot(levels: np.ndarray) -> np.ndarray:
    """``[B, 48]`` uint8 one-hot of ``[B, 16]`` risk levels in {0, 1, 2}."""
    return _levels_one_hot(np.ascontiguousarray(levels, np.int8))


@_guarded
def sample_rows(cdf: np.ndarray, index: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``[N]`` int64 actions, row i drawn from the cumulative distribution ``cdf[index[i]]`` with the uniform ``u[i]``
    (:func:`_sample_rows`)."""
    return _sample_rows(_f64(cdf), _i64(index), _f64(u))
