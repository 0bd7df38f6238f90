"""socialnav: socially compliant navigation learned from pedestrian demonstrations.

Importing it first pins the CPU float path (``socialnav.floatpath``): results are then the same bytes on
every x86-64 machine with AVX2, unless ``SOCIALNAV_FLOAT_PATH=native``.
"""

from socialnav import floatpath as _floatpath

_floatpath.pin()
