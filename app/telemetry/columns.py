"""Arrow columns for `send_columns`, built directly.

rr.Scalars.columns() costs ~60 us per call in conversions; these build the same
arrow arrays directly (send_columns only asks for the descriptor and the array).
`Times(ns)` is a `sim_time` index column; `scalars`, `strips` and `points` are
component columns of rr.Scalars, rr.LineStrips2D and rr.Points2D.
"""

from __future__ import annotations

import functools

import numpy as np
import pyarrow as pa
import rerun as rr

from app.telemetry.schema import TIMELINE

_SCALARS = rr.Scalars.descriptor_scalars()
_STRIPS = rr.LineStrips2D.descriptor_strips()
_POSITIONS = rr.Points2D.descriptor_positions()
_VEC2 = pa.list_(pa.field("item", pa.float32(), nullable=False), 2)
_STRIP = pa.list_(pa.field("item", _VEC2, nullable=False))
_DURATION = pa.duration("ns")


class Times:
    """A `sim_time` index column from integer ns (what rr.TimeColumn builds)."""

    __slots__ = ("array",)

    def __init__(self, ns: np.ndarray) -> None:
        ns = np.ascontiguousarray(ns, dtype=np.int64)
        self.array = pa.Array.from_buffers(_DURATION, len(ns), [None, pa.py_buffer(ns)])

    def timeline_name(self) -> str:
        return TIMELINE

    def as_arrow_array(self) -> pa.Array:
        return self.array


class _Column:
    __slots__ = ("array", "descriptor")

    def __init__(self, descriptor: rr.ComponentDescriptor, array: pa.Array) -> None:
        self.descriptor, self.array = descriptor, array

    def component_descriptor(self) -> rr.ComponentDescriptor:
        return self.descriptor

    def as_arrow_array(self) -> pa.Array:
        return self.array


@functools.lru_cache(maxsize=256)
def _offsets(n: int, width: int) -> pa.Array:
    """List offsets of n rows of `width` values (arrow arrays are immutable: cached)."""
    return pa.array(np.arange(0, n * width + 1, width, dtype=np.int32))


def scalars(values: np.ndarray) -> _Column:
    """Rows of Scalars: (n,) -> one value per row, (n, k) -> k values per row (float64)."""
    values = np.ascontiguousarray(values, dtype=np.float64)
    width = 1 if values.ndim == 1 else values.shape[1]
    flat = pa.array(values.reshape(-1), type=pa.float64())
    return _Column(_SCALARS, pa.ListArray.from_arrays(_offsets(len(values), width), flat))


def _vec2(points: np.ndarray) -> pa.Array:
    flat = pa.array(np.ascontiguousarray(points, dtype=np.float32).reshape(-1), pa.float32())
    return pa.FixedSizeListArray.from_arrays(flat, type=_VEC2)


def strips(pieces: list[np.ndarray]) -> _Column:
    """One row holding one line strip per (n_i, 2) array."""
    lengths = np.cumsum([0] + [len(p) for p in pieces], dtype=np.int32)
    inner = pa.ListArray.from_arrays(pa.array(lengths), _vec2(np.vstack(pieces)), type=_STRIP)
    return _Column(_STRIPS, pa.ListArray.from_arrays(_offsets(1, len(pieces)), inner))


def points(xy: np.ndarray) -> _Column:
    """One row holding the (n, 2) points."""
    return _Column(_POSITIONS, pa.ListArray.from_arrays(_offsets(1, len(xy)), _vec2(xy)))
