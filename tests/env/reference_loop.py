"""The control interval as it was computed before it was vectorised (85fd17d): k calls of a one-frame step.

Kept verbatim as the reference of ``tests/env/test_vectorised_decision.py``: the vectorised
:func:`socialnav.env.replay.step_decision` and :func:`~socialnav.env.replay.step_ground_truth_decision`
must give bit-identical states and observations. Only the per-frame helpers (neighbour gather,
observation, contact test) come from the library.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from socialnav.env.replay import (
    SPEED_EPS,
    EnvParams,
    EnvState,
    Reason,
    _observe,
    check_actions,
    contact_starts,
    ground_truth_motion,
    in_contact,
    wrap_angle,
)


def _advance(scene, s: EnvState, pos, heading, speed, params: EnvParams, terminate_on_collision: bool):
    alive = ~s.done
    a2 = alive[:, None]
    xmin, ymin, xmax, ymax = scene.bounds
    pos = np.where(a2, np.clip(pos, [xmin, ymin], [xmax, ymax]), s.pos)
    new = replace(s, pos=pos, heading=np.where(alive, heading, s.heading), prev_heading=s.heading,
                  speed=np.where(alive, speed, s.speed), frame=s.frame + alive, t=s.t + alive)
    obs = _observe(scene, new)
    contact = in_contact(obs, params) & alive
    event = contact_starts(contact, s.in_contact)
    dg = new.pos - new.goal
    reached = (np.einsum("bc,bc->b", dg, dg) <= params.goal_radius ** 2) & alive
    collided = contact & terminate_on_collision
    at_goal = reached & ~collided
    truncated = alive & ~collided & ~at_goal & (new.t >= new.horizon)
    reason = s.reason.copy()
    reason[at_goal] = Reason.GOAL
    reason[collided] = Reason.COLLISION
    reason[truncated] = Reason.TIMEOUT
    new = replace(new, done=s.done | collided | at_goal | truncated, reason=reason, at_goal=s.at_goal | at_goal,
                  collided=s.collided | collided, in_contact=np.where(alive, contact, s.in_contact),
                  contacts=s.contacts + event, ever_collided=s.ever_collided | contact)
    obs = replace(obs, heading=new.heading, prev_heading=new.prev_heading, speed=new.speed, pos=new.pos,
                  at_goal=new.at_goal, collided=new.collided, done=new.done)
    return new, obs


def step(scene, s, actions, params, terminate_on_collision=None):
    a = check_actions(actions, s.batch)
    toc = params.terminate_on_collision if terminate_on_collision is None else terminate_on_collision
    heading = wrap_angle(s.heading + params.actions.dh[a])
    speed = np.clip(s.speed + params.actions.dv[a], 0.0, params.v_max)
    c, si = np.cos(heading), np.sin(heading)
    pos = s.pos + (speed * params.dt)[:, None] * np.stack([c, si], axis=1)
    return _advance(scene, s, pos, heading, speed, params, toc)


def step_ground_truth(scene, s, params):
    pos, heading, speed = ground_truth_motion(scene, s.col, s.frame + 1)
    heading = np.where(speed > SPEED_EPS, heading, s.heading)
    return _advance(scene, s, pos, heading, speed, params, terminate_on_collision=False)


def _hold(s, obs, before, params, move):
    for _ in range(params.control_every - 1):
        if s.done.all():
            break
        s, obs = move(s)
    s = replace(s, prev_heading=before.heading)
    return s, replace(obs, prev_heading=s.prev_heading)


def step_decision(scene, s, actions, params, terminate_on_collision=None):
    new, obs = step(scene, s, actions, params, terminate_on_collision)
    keep = np.full(s.batch, params.actions.keep, np.int64)
    return _hold(new, obs, s, params, lambda st: step(scene, st, keep, params, terminate_on_collision))


def step_ground_truth_decision(scene, s, params):
    new, obs = step_ground_truth(scene, s, params)
    return _hold(new, obs, s, params, lambda st: step_ground_truth(scene, st, params))


def step_decision_with_events(scene, s, actions, params, toc, events):
    """One decision per episode, each on its own (B = 1): the action, then held frames until k or the first
    frame at which ``events.fires`` on the risk levels of that frame's observation against the decision's."""
    from socialnav.env.replay import take

    news = []
    keep = np.array([params.actions.keep])
    for b in range(s.batch):
        one, obs0 = take(scene, s, np.array([b]))
        then = events.levels(obs0)
        new, obs = step(scene, one, np.asarray(actions)[[b]], params, toc)
        for _ in range(params.control_every - 1):
            if new.done[0] or events.fires(events.levels(obs), then)[0]:
                break
            new, obs = step(scene, new, keep, params, toc)
        news.append(replace(new, prev_heading=one.heading))
    state = EnvState(**{f: np.concatenate([getattr(n, f) for n in news]) for f in EnvState.__dataclass_fields__})
    return state, _observe(scene, state)
