"""
Per-world arrays whose rows do not all share the same L1 cache sets.

A (rows, N) array holds one row per quantity. When a row is a multiple of 4 KiB long
(N = 4096 doubles: the default ``num_worlds``), element w of every row of every such
array falls in the same L1 set, and a kernel pass that reads 16 rows overflows the set's
8 ways: each access goes to L2. Measured on the trainer at N = 4096: 246 ns a world-step
with all arrays at one 4 KiB phase, 187 ns with the world's scratch moved by 1-3 KiB (and
184 ns at N = 4160, which has no such alignment). :func:`world_rows` starts each new array
at the next of several phases; rows within one array keep their stride.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

PAGE = 4096
PHASE_STEP = 9 * 64  # bytes: 9 cache lines, so that 7 arrays in a row get distinct sets
_phases = itertools.count()


def world_rows(shape: int | tuple[int, ...], dtype=np.float64, fill=0) -> np.ndarray:
    """Return a C-contiguous array of ``shape`` filled with ``fill``, at the next phase."""
    shape = (shape,) if isinstance(shape, int) else tuple(shape)
    dtype = np.dtype(dtype)
    size = math.prod(shape) * dtype.itemsize
    buffer = np.empty(size + PAGE, dtype=np.uint8)
    phase = next(_phases) * PHASE_STEP % PAGE
    start = (phase - buffer.ctypes.data) % PAGE
    array = buffer[start:start + size].view(dtype).reshape(shape)
    array.fill(fill)
    return array
