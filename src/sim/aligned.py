"""64-byte aligned arrays, for what is handed to proxsuite.

Eigen's vectorised kernels take different paths (and round differently, ~1e-16) on
differently aligned input: the same QP solved from two numpy arrays that differ only in
their address gave different answers. Aligned buffers remove proxsuite's share of that.
What is left (BLAS, Eigen temporaries on the stack) makes a repeated run differ from
the first by ~1e-14 m now and then instead of not at all (tests/test_robustness.py).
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
