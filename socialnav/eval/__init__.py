"""Evaluation rollouts, metrics, drift and confidence intervals (docs/method.md §6).

- :mod:`socialnav.eval.trace`: :class:`~socialnav.eval.trace.EpisodeTrace`, one evaluated episode;
- :mod:`socialnav.eval.outcome`: the outcome vocabulary (success, goal_after_collision, collision, timeout);
- :mod:`socialnav.eval.rollout`: lock-step evaluation episodes and drift segments;
- :mod:`socialnav.eval.metrics`: per-episode metrics from :class:`~socialnav.eval.trace.EpisodeTrace` records;
- :mod:`socialnav.eval.shared`: who caused each collision, and the field's shared metrics (SPL, Col-II, TTC, jerk);
- :mod:`socialnav.eval.stats`: bootstrap and t confidence intervals.

Submodules are imported explicitly: importing the package (or ``trace``, ``outcome``, ``metrics``,
``shared``, ``stats``) does not import torch.
"""
