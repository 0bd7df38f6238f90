"""Rerun recordings of evaluated episodes (:mod:`socialnav.viz.recording`). The only package that imports
``rerun``.

Submodules are imported explicitly (``from socialnav.viz.recording import write_recordings``):
importing the package imports nothing else, so not rerun either.
"""
