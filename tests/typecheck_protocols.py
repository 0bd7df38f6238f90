"""Not a test module: the type checker's proof that every trainer and policy solver has its protocol's members.

``make test`` runs mypy over this file (pyproject.toml, [tool.mypy]); each function only type-checks when the
class satisfies the protocol (a missing or mistyped member is a type error here), and none is ever called.
"""

from __future__ import annotations

from socialnav.il.adversarial import Airl, Gail
from socialnav.il.bc import BehaviourCloning
from socialnav.irl.medirl import Medirl
from socialnav.rl.a2c import A2C
from socialnav.rl.sb3_ppo import SB3PPO
from socialnav.rl.solver import PolicySolver
from socialnav.training import Trainer


def medirl(t: Medirl) -> Trainer:
    return t


def behaviour_cloning(t: BehaviourCloning) -> Trainer:
    return t


def gail(t: Gail) -> Trainer:
    return t


def airl(t: Airl) -> Trainer:
    return t


def a2c(s: A2C) -> PolicySolver:
    return s


def sb3_ppo(s: SB3PPO) -> PolicySolver:
    return s
