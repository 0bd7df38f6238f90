"""Gymnasium adapter of the lock-step replay environment (the ``gym`` extra: ``pip install -e '.[gym]'``).

Importing this package registers ``socialnav/Replay-v0``:

    import gymnasium, socialnav.gym
    envs = gymnasium.make_vec("socialnav/Replay-v0", num_envs=430, scene="students003", feature_set="risk")
    env = gymnasium.make("socialnav/Replay-v0", scene="students003", feature_set="risk")   # one episode at a time

(or, without the import, the id ``"socialnav.gym:socialnav/Replay-v0"``). The classes, their
options (reward, autoreset mode, queue order) and the step semantics are in
:mod:`socialnav.gym.env`. Nothing outside this package imports Gymnasium, except the SB3 solver
(:mod:`socialnav.rl.sb3_ppo`, the ``sb3`` extra).
"""

from __future__ import annotations

import gymnasium

ENV_ID = "socialnav/Replay-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point="socialnav.gym.env:ReplayEnv",
                       vector_entry_point="socialnav.gym.env:ReplayVectorEnv")
