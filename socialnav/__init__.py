"""socialnav: socially compliant navigation learned from pedestrian demonstrations.

Importing it first pins the CPU float path (``socialnav.floatpath``): results are then the same bytes on
every machine of one processor class (``floatpath.cpu_class``), unless ``SOCIALNAV_FLOAT_PATH=native``.
"""

from socialnav import floatpath as _floatpath

_floatpath.pin()
