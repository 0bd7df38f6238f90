"""Pedestrian scenes: the Scene container (``scene``), raw-file parsers (``vsp``, ``text_formats``,
``interpolate``), hand-built scenes (``synthetic``) and fetch with pinned sources (``fetch``).

Submodules are imported explicitly (``from socialnav.data.scene import Scene``): importing the
package imports nothing else.
"""
