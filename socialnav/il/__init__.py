"""Imitation-learning baselines on the project's environment, features and policy net.

- :mod:`socialnav.il.bc`: behaviour cloning (``bc_risk``, ``bc_risk_ext``);
- :mod:`socialnav.il.adversarial`: GAIL (Ho & Ermon 2016, ``gail_risk``) and AIRL (Fu et al. 2018,
  ``airl_risk``), their policy trained by the configured solver (``rl.solver``: A2C or SB3 PPO);
- :mod:`socialnav.il.demos`: what they share: the demonstrations with the expert's actions, transitions and
  sampled rollouts (the history columns every trainer writes are :func:`socialnav.training.outcome_row`'s).

Each trainer is a :class:`socialnav.training.TrainerBase` (the :class:`socialnav.training.Trainer` protocol,
like :class:`socialnav.irl.medirl.Medirl`), so :func:`socialnav.training.train` runs it with a checkpoint and
a history row per iteration and resumes it bit for bit; the policy is a
:class:`~socialnav.rl.networks.PolicyNet`, so `select`, `evaluate`, the recordings and the report treat these
methods like MEDIRL.
"""
