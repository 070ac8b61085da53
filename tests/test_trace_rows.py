"""The frame ring's fast row writer (teleop/trace_rows.py) writes the very bytes numpy's row
assignment, its reference, writes: any doubles (NaN, infinities, signed zeros, subnormals),
ints, bools and numpy scalars, in any row; a wrong count is refused."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from teleop.trace_rows import row_writer, write_row_reference

WIDTH, ROWS = 7, 5
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True, width=64),
    st.integers(min_value=-(2**62), max_value=2**62),
    st.booleans(),
    st.floats(allow_nan=False, width=64).map(np.float64),
)


@given(st.lists(st.lists(NUMBERS, min_size=WIDTH, max_size=WIDTH), min_size=1, max_size=12))
def test_rows_are_the_bytes_of_the_reference(rows: list[list[float]]) -> None:
    fast, reference = np.full((ROWS, WIDTH), np.nan), np.full((ROWS, WIDTH), np.nan)
    write, row_bytes = row_writer(fast)
    for i, values in enumerate(rows):  # rows written again as a ring is
        write((i % ROWS) * row_bytes, *values)
        write_row_reference(reference, i % ROWS, *values)
    assert fast.tobytes() == reference.tobytes()


def test_a_nan_payload_and_a_negative_zero_are_kept() -> None:
    payload = struct.unpack("=d", struct.pack("=Q", 0x7FF8_0000_0000_1234))[0]
    ring = np.zeros((2, 3))
    write, row_bytes = row_writer(ring)
    write(row_bytes, payload, -0.0, math.inf)
    assert ring[1].view(np.uint64)[0] == 0x7FF8_0000_0000_1234
    assert math.copysign(1.0, ring[1, 1]) == -1.0 and ring[1, 2] == math.inf
    assert ring[0].tolist() == [0.0, 0.0, 0.0]  # the other row untouched


def test_a_wrong_count_and_a_ring_it_cannot_write_are_refused() -> None:
    write, _ = row_writer(np.zeros((2, 3)))
    with pytest.raises(struct.error):
        write(0, 1.0, 2.0)
    with pytest.raises(ValueError, match="C-contiguous float64"):
        row_writer(np.zeros((3, 2)).T)
    with pytest.raises(ValueError, match="C-contiguous float64"):
        row_writer(np.zeros((2, 3), dtype=np.float32))
