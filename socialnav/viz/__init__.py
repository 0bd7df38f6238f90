"""Rerun recordings of evaluated episodes. The only package that imports ``rerun``.

- :mod:`socialnav.viz.layout`: recording ids, entity paths, colours, the blueprint;
- :mod:`socialnav.viz.scene_layer`: the crowd of a scene, once per scene;
- :mod:`socialnav.viz.recording`: one small file per episode, the recordings index;
- :mod:`socialnav.viz.view`: the viewer command, its layout file, a headless screenshot.

Submodules are imported explicitly (``from socialnav.viz.recording import write_recordings``):
importing the package imports nothing else, so not rerun either.
"""
