"""Batched lock-step replay environment (:mod:`socialnav.env.replay`) and the 35-action table
(:mod:`socialnav.env.actions`).

Submodules are imported explicitly (``from socialnav.env.replay import reset, step``): importing
the package imports nothing else.
"""
