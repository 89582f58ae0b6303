"""64-byte aligned arrays, for what is handed to proxsuite.

These were meant to make proxsuite's solves reproducible, but its AVX builds also
depend on where their own buffers sit, which no input can fix; sim.proxsuite_build
loads the generic build instead, which gives the same answer at any input address
(checked at 8 alignments). The copies are kept as they cost little; they are no longer
what makes a run repeat bit for bit.
"""

import numpy as np

ALIGNMENT_BYTES = 64


def aligned_zeros(shape: int | tuple[int, ...]) -> np.ndarray:
    """A C-contiguous float64 array of zeros whose data starts on a 64-byte boundary."""
    shape = (shape,) if isinstance(shape, int) else tuple(shape)
    size = int(np.prod(shape)) if shape else 1
    raw = np.zeros(size * 8 + ALIGNMENT_BYTES, dtype=np.uint8)
    offset = (-raw.ctypes.data) % ALIGNMENT_BYTES
    return raw[offset : offset + size * 8].view(np.float64).reshape(shape)
