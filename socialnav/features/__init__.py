"""Feature sets (goal, risk, SAM, Vasquez) behind one registry: ``socialnav.features.core.make_feature_set``.

Submodules are imported explicitly (``from socialnav.features.core import make_feature_set``):
importing the package imports nothing else.
"""
