"""Controllers with one batched interface (docs/method.md §5): learned policy, potential field, social force,
ORCA, straight to goal, keep course, ground truth.

- :mod:`socialnav.control.base`: the :class:`~socialnav.control.base.Controller` interface;
- :mod:`socialnav.control.baselines`: the hand-designed controllers;
- :mod:`socialnav.control.learned`: the learned policies (imports torch);
- :mod:`socialnav.control.registry`: ``make_controller(method, env, baselines, features, checkpoint=...)``
  builds any of them by method name.

Submodules are imported explicitly: importing the package imports nothing else (not torch).
"""
