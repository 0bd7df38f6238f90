"""Checkpoint selection: for each seed of a method, the iteration to evaluate (paper Sec. V-B).

- :mod:`socialnav.selection.rules`: the rules and the choice (``selected.json``);
- :mod:`socialnav.selection.checked`: what a run must be to be chosen from, and the check that evaluation and
  the recordings read the very checkpoint chosen.

It serves every learned method, whatever its trainer. Submodules are imported explicitly.
"""
