"""Bases that parametrise an input sequence: U = Φ c (section 5 of the paper, docs/model.md).

A :class:`Basis` is an N_c x n matrix Φ with a name. The pattern generator only ever
sees Φ: pulse (the conventional MPC, Φ = I), Laguerre (eq. 14-18), Haar with blocking
(eq. 21-31) and a user's own matrix are all just constructors of it.
"""

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from sim.errors import BasisError


@dataclass(frozen=True, eq=False)
class Basis:
    """An input parametrisation U = Φ c over a control horizon.

    Attributes:
        name: a label for summaries and plots, e.g. ``"laguerre(a=0.3, N=10)"``.
        matrix: Φ, shape (N_c, n): column j is the j-th basis function sampled over the horizon.
    """

    name: str
    matrix: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        phi = np.array(self.matrix, dtype=float, copy=True)
        if phi.ndim != 2:
            raise BasisError(f"basis {self.name!r}: Φ must be a 2-D matrix, got {phi.ndim}-D")
        rows, cols = phi.shape
        if cols < 1 or cols > rows:
            raise BasisError(
                f"basis {self.name!r}: Φ is {rows} x {cols}; it needs 1 <= n <= N_c columns"
            )
        if not np.all(np.isfinite(phi)):
            raise BasisError(f"basis {self.name!r}: Φ has NaN or infinite entries")
        singular = np.linalg.svd(phi, compute_uv=False)
        if singular[-1] <= 1e-9 * max(singular[0], 1e-300):
            rank = int(np.sum(singular > 1e-9 * singular[0]))
            raise BasisError(
                f"basis {self.name!r}: Φ ({rows} x {cols}) has rank {rank}; its columns must be "
                "linearly independent"
            )
        phi.setflags(write=False)
        object.__setattr__(self, "matrix", phi)

    @property
    def horizon(self) -> int:
        """N_c: the number of samples the basis spans."""
        return self.matrix.shape[0]

    @property
    def n_inputs(self) -> int:
        """n: the number of coefficients the QP optimises."""
        return self.matrix.shape[1]

    @cached_property
    def shift(self) -> np.ndarray:
        """Coefficients of the plan shifted by one sample (see :func:`shift_operator`)."""
        return shift_operator(self.matrix)


def shift_operator(phi: np.ndarray) -> np.ndarray:
    """Coefficients of the plan shifted by one sample, as a matrix on c (n x n).

    The shifted input is [u_1, ..., u_{N_c-1}, u_{N_c-1}]; it is projected back onto the
    span of Φ in the least-squares sense. Used to warm-start the next solve.
    """
    shift = np.eye(phi.shape[0], k=1)
    shift[-1, -1] = 1.0
    return np.linalg.pinv(phi) @ shift @ phi


def pulse(horizon: int) -> Basis:
    """The conventional MPC: one coefficient per sample (Φ = I), eq. (12-13)."""
    _check_horizon(horizon)
    return Basis("pulse", np.eye(horizon))


def laguerre(horizon: int, pole: float = 0.3, n_functions: int = 10) -> Basis:
    """Discrete Laguerre functions l_1..l_N sampled over the horizon (eq. 14-18).

    Eq. (16) as printed puts sqrt(1 - a²) below the diagonal of A_l; the functions are
    orthonormal (to machine precision over a long horizon) when the sub-diagonal
    entries are (-a)^(i-j-1) (1 - a²), which is what is built here. Over a short
    horizon they are only approximately orthonormal (their tails are cut).

    Args:
        horizon: N_c, the number of samples.
        pole: a, in [0, 1). a = 0 with N = N_c gives the pulse basis exactly.
        n_functions: N, in 1..N_c.
    """
    _check_horizon(horizon)
    if not (np.isfinite(pole) and 0.0 <= pole < 1.0):
        raise BasisError(f"Laguerre pole a must be in [0, 1), got {pole}")
    if not (isinstance(n_functions, int | np.integer) and 1 <= n_functions <= horizon):
        raise BasisError(f"Laguerre N must be an integer in 1..{horizon}, got {n_functions}")
    return Basis(
        f"laguerre(a={pole:g}, N={n_functions})",
        laguerre_functions(pole, n_functions, horizon),
    )


def laguerre_functions(pole: float, n_functions: int, n_samples: int) -> np.ndarray:
    """Rows L_k^T, k = 0..n_samples-1, of the Laguerre recursion L_{k+1} = A_l L_k (eq. 15).

    Returns:
        Array (n_samples, n_functions).
    """
    a = pole
    beta = 1.0 - a * a
    i, j = np.indices((n_functions, n_functions))
    a_l = np.where(i > j, (-a) ** np.maximum(i - j - 1, 0) * beta, 0.0) + a * np.eye(n_functions)
    # eq. (14): L_0 = sqrt(1 - a²) [1, -a, a², ...]
    l_k = np.sqrt(beta) * (-a) ** np.arange(n_functions)
    rows = np.empty((n_samples, n_functions))
    for k in range(n_samples):
        rows[k] = l_k
        l_k = a_l @ l_k
    return rows


def haar_matrix(horizon: int) -> np.ndarray:
    """The orthonormal Haar transform H (N_c x N_c, N_c a power of two), eq. (21-27).

    Row 0 is the constant h_0; then the wavelets h_{m,k} from the coarsest scale to the
    finest, each scale ordered by its shift k. C_h = H U (eq. 26), U = Hᵀ C_h (eq. 25).
    """
    _check_horizon(horizon)
    levels = int(round(np.log2(horizon)))
    if 2**levels != horizon:
        raise BasisError(f"Haar needs a horizon that is a power of two, got {horizon}")
    rows = [np.full(horizon, 1.0 / np.sqrt(horizon))]
    for scale in range(levels):
        n_shifts = 2**scale
        width = horizon // n_shifts
        for k in range(n_shifts):
            row = np.zeros(horizon)
            start = k * width
            row[start : start + width // 2] = 1.0
            row[start + width // 2 : start + width] = -1.0
            rows.append(row / np.sqrt(width))
    return np.array(rows)


def haar(horizon: int, keep: int | None = None) -> Basis:
    """Haar functions with blocking (eq. 28-35): U = Hᵀ B_blk c.

    Blocking keeps ``keep`` of the N_c wavelet coefficients. It drops the finest-scale
    wavelets that sit at the far end of the horizon, so the input there is held constant
    over pairs of samples while the near future keeps full resolution.

    Args:
        horizon: N_c, a power of two.
        keep: the number of coefficients kept, 1..N_c; all (no blocking) by default.
    """
    h = haar_matrix(horizon)
    keep = horizon if keep is None else keep
    if not (isinstance(keep, int | np.integer) and 1 <= keep <= horizon):
        raise BasisError(f"Haar blocking must keep an integer in 1..{horizon} coefficients")
    kept = np.arange(keep)  # rows are ordered coarse to fine, near to far within a scale
    return Basis(f"haar({keep}/{horizon})", h[kept].T)


def from_matrix(matrix: np.ndarray, name: str = "user") -> Basis:
    """A user's own basis: any N_c x n matrix of full column rank."""
    return Basis(name, np.asarray(matrix, dtype=float))


def _check_horizon(horizon: int) -> None:
    if not (isinstance(horizon, int | np.integer) and horizon >= 1):
        raise BasisError(f"a basis needs a horizon of at least one sample, got {horizon!r}")
