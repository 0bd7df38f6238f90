"""Component columns as arrow arrays built directly, for ``send_columns`` (the episode files' encoding).

The archetype helpers (``rr.Transform3D.columns``, ``rr.LineStrips2D(...)``) cost ~0.5 ms a call in
Python, about what all the rest of an episode costs; the arrow arrays built here cost microseconds.
Same components, descriptors and arrow types, so the files are what the archetypes would write.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.components as rrc

from socialnav.viz.rrd import StableRecording


class Arrow:
    """A component batch around a ready arrow array."""

    def __init__(self, descriptor: rr.ComponentDescriptor, array: pa.Array) -> None:
        self._descriptor = descriptor
        self._array = array

    def component_descriptor(self) -> rr.ComponentDescriptor:
        return self._descriptor

    def as_arrow_array(self) -> pa.Array:
        return self._array


STRIPS_TYPE = rrc.LineStrip2DBatch([np.zeros((2, 2), np.float32)]).as_arrow_array().type
VEC3_TYPE = rrc.Translation3DBatch(np.zeros((1, 3), np.float32)).as_arrow_array().type
QUAT_TYPE = rrc.RotationQuatBatch(np.zeros((1, 4), np.float32)).as_arrow_array().type

D_STRIPS, D_STRIP_COLOURS, D_STRIP_RADII = (rr.LineStrips2D.descriptor_strips(), rr.LineStrips2D.descriptor_colors(),
                                            rr.LineStrips2D.descriptor_radii())
D_TRANSLATION, D_QUATERNION = rr.Transform3D.descriptor_translation(), rr.Transform3D.descriptor_quaternion()
D_SCALARS, D_NAMES, D_TEXT = (rr.Scalars.descriptor_scalars(), rr.SeriesLines.descriptor_names(),
                              rr.TextLog.descriptor_text())


def strips(descriptor: rr.ComponentDescriptor, lines: Sequence[np.ndarray]) -> Arrow:
    """``LineStrip2D`` batch of ``lines`` (each ``[m, 2]``)."""
    lengths = np.array([len(x) for x in lines], np.int64)
    offsets = pa.array(np.concatenate([[0], np.cumsum(lengths)]).astype(np.int32))
    flat = pa.array(np.concatenate(lines).astype(np.float32).reshape(-1), pa.float32())
    points = pa.FixedSizeListArray.from_arrays(flat, type=STRIPS_TYPE.value_type)
    return Arrow(descriptor, pa.ListArray.from_arrays(offsets, points, type=STRIPS_TYPE))


def fixed(values: np.ndarray, typ: pa.DataType) -> pa.Array:
    """``[n, k]`` float32 values as a fixed-size-list array of ``typ`` (vectors, quaternions)."""
    return pa.FixedSizeListArray.from_arrays(pa.array(np.ascontiguousarray(values, np.float32).reshape(-1)), type=typ)


def rows(descriptor: rr.ComponentDescriptor, values: pa.Array,
         lengths: np.ndarray | Sequence[int] | None = None) -> Arrow:
    """A component column: one value per row, or ``lengths[i]`` values on row ``i``."""
    if lengths is None:
        offsets = np.arange(len(values) + 1, dtype=np.int32)
    else:
        offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int32)
    return Arrow(descriptor, pa.ListArray.from_arrays(pa.array(offsets), values))


def static(rec: StableRecording, path: str, *batches: Arrow) -> None:
    """One static chunk: every batch is one row's value."""
    rec.send_columns(path, [], [rows(b.component_descriptor(), b.as_arrow_array(), [len(b.as_arrow_array())])
                                for b in batches], strict=True)


def sparse(batch: Arrow, present: np.ndarray, lengths: np.ndarray | None = None) -> Arrow:
    """A column with the batch's values on the rows where ``present`` (all of them on the first such row,
    unless ``lengths`` splits them) and null elsewhere: "not logged at this row", which latest-at skips."""
    values = batch.as_arrow_array()
    if lengths is None:
        lengths = np.zeros(len(present), np.int64)
        lengths[np.flatnonzero(present)[0]] = len(values)
    offsets = np.concatenate([[0], np.cumsum(np.where(present, lengths, 0))]).astype(np.int32)
    mask = np.concatenate([~np.asarray(present, bool), [False]])
    return Arrow(batch.component_descriptor(), pa.ListArray.from_arrays(pa.array(offsets, mask=mask), values))


def rgba(colour: Sequence[int]) -> int:
    """An ``(r, g, b, a)`` colour as rerun's packed ``0xRRGGBBAA``."""
    r, g, b, a = colour
    return (int(r) << 24) | (int(g) << 16) | (int(b) << 8) | int(a)
