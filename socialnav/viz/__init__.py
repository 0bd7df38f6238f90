"""Rerun recordings of evaluated episodes. The only package that imports ``rerun``.

- :mod:`socialnav.viz.layout`: recording ids, entity paths, colours, the blueprint;
- :mod:`socialnav.viz.scene_layer`: the crowd of a scene, once per scene;
- :mod:`socialnav.viz.episode`: one small file per episode, its recordings-index row;
- :mod:`socialnav.viz.writer`: a folder of episode files and its index, in a writer process;
- :mod:`socialnav.viz.arrow`: the episode files' columns as arrow arrays;
- :mod:`socialnav.viz.rrd`: stable ids and canonical bytes of a recording;
- :mod:`socialnav.viz.view`: the viewer command, its layout file, a headless screenshot.

Submodules are imported explicitly (``from socialnav.viz.writer import write_recordings``):
importing the package imports nothing else, so not rerun either.
"""
