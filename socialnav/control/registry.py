"""``make_controller``: any evaluated method's controller by name, from its registry entry (``socialnav.methods``:
a baseline names its controller class and params section, a learned method loads its checkpoint)."""

from __future__ import annotations

from pathlib import Path

from socialnav.config import BaselinesConfig, FeaturesConfig
from socialnav.control.base import Controller
from socialnav.control.baselines import Scheduled
from socialnav.env.replay import EnvParams
from socialnav.errors import InputError
from socialnav.methods import method_spec


def make_controller(method: str, env: EnvParams, baselines: BaselinesConfig, features: FeaturesConfig,
                    checkpoint: str | Path | None = None, device: str = "cpu") -> Controller:
    """The controller of ``method``.

    Args:
        method: a method of the registry (``socialnav.methods.method_spec``).
        env: the environment constants of the scene it will run in.
        baselines: the ``baselines`` params section (potential field, social force, ORCA).
        features: the ``features`` params section (the feature set of a learned method, the risk events).
        checkpoint: learned methods load their policy (and reward net) from it
            (:func:`socialnav.rl.checkpoint.load_policy`).
        device: torch device of a learned policy.

    Raises InputError for an unknown method (naming the known ones) or a learned method without
    a checkpoint. Only learned methods import torch.
    """
    try:
        spec = method_spec(method)
    except ValueError as e:
        raise InputError(str(e)) from None
    if not spec.learned:
        assert spec.controller is not None   # every baseline names its controller (socialnav.methods)
        base = method_spec(spec.controller)      # a scheduled baseline's controller is its base method's
        cls = base.load_controller()
        section = base.params_section
        controller = cls(env) if section is None else cls(env, getattr(baselines, section))
        if spec.decide_every is None:
            return controller
        from socialnav.features.core import make_feature_set

        risk = make_feature_set("risk", features, env)
        return Scheduled(controller, spec.decide_every, risk.events, risk)
    if checkpoint is None:
        raise InputError(f"{method}: a learned method needs a checkpoint")
    from socialnav.control.learned import LearnedPolicy
    from socialnav.features.core import make_feature_set
    from socialnav.rl.checkpoint import load_policy

    policy, reward_net, meta = load_policy(Path(checkpoint))
    fs = make_feature_set(meta["feature_set"], features, env)
    return LearnedPolicy(env, method, policy, fs, reward_net, device=device)
