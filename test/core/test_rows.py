"""world_rows: per-world arrays at distinct 4 KiB phases (core/rows.py)."""

import numpy as np
from pulltoy_ros.core.rows import PAGE, world_rows


def test_consecutive_arrays_start_at_distinct_phases():
    arrays = [world_rows((9, 4096)) for _ in range(7)]
    assert len({a.ctypes.data % PAGE for a in arrays}) == 7


def test_array_is_c_contiguous_filled_and_of_its_type():
    array = world_rows((2, 5), np.int64, fill=3)
    assert array.flags.c_contiguous and array.flags.writeable
    assert array.dtype == np.int64 and array.shape == (2, 5)
    assert (array == 3).all()
    vector = world_rows(4, fill=np.nan)
    assert vector.shape == (4,) and np.isnan(vector).all()
    assert vector.ctypes.data % 64 == 0
