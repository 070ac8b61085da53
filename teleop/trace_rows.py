"""A frame ring's rows (`TraceRecorder.frame`) written by the loop at one call a tick.

`ring[row] = values` (the reference, `write_row_reference`) makes numpy discover the tuple's
length and type before it converts each value: about 1.4 us for the peel's 50 values. A
`struct.pack_into` of the same doubles straight into the ring's memory takes about 0.5 us and
writes the very same bits (an IEEE double is copied as it is, NaN included; ints and numpy
scalars are converted by `float`, as numpy does). tests/test_trace_rows.py checks that the two
agree byte for byte.
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Callable

import numpy as np


def row_writer(ring: np.ndarray) -> tuple[Callable[..., None], int]:
    """(write, row_bytes) for a C-contiguous float64 `ring` (rows, width): `write(row *
    row_bytes, *values)` puts the `width` numbers `values` in row `row`; a wrong count raises
    struct.error (as numpy raises ValueError)."""
    if ring.dtype != np.float64 or ring.ndim != 2 or not ring.flags.c_contiguous:
        raise ValueError(f"row_writer: expected a C-contiguous float64 (rows, width) ring, got {ring.dtype}")
    pack = struct.Struct(f"={ring.shape[1]}d").pack_into
    return functools.partial(pack, memoryview(ring).cast("B")), ring.strides[0]


def write_row_reference(ring: np.ndarray, row: int, *values: float) -> None:
    """What `row_writer`'s write does, in numpy."""
    ring[row] = values
