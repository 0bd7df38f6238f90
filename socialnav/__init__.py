"""socialnav: socially compliant navigation learned from pedestrian demonstrations.

Importing it first pins the CPU float path (``socialnav.floatpath``): results are then the same bytes on
every machine of one processor class (``floatpath.cpu_class``), unless ``SOCIALNAV_FLOAT_PATH=native``.
"""

import os as _os
from pathlib import Path as _Path

from socialnav import floatpath as _floatpath

_floatpath.pin()
# The compiled kernels' machine code (socialnav.env.kernels) is cached outside the source tree: DVC hashes
# socialnav/env as a stage dependency, and numba's default cache sits beside the source.
if not _os.environ.get("NUMBA_CACHE_DIR"):
    _os.environ["NUMBA_CACHE_DIR"] = str(_Path(_os.environ.get("XDG_CACHE_HOME") or _Path.home() / ".cache")
                                         / "socialnav" / "numba")
