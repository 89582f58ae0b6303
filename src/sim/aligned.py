"""64-byte aligned arrays, for what is handed to proxsuite.

Eigen's vectorised kernels take different paths (and round differently, ~1e-16) on
differently aligned input: the same QP solved from two numpy arrays that differ only in
their address gave different answers, and a walk (a chaotic system) diverged from its
own replay in the same process. Aligned buffers remove proxsuite's share of that.
Separate processes allocate alike, so a run repeated from the command line with the
same seed is reproducible bit for bit (tests/test_robustness.py checks it).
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
