"""Which basis goes on which input channel, from the names a user gives.

The paper's defaults (docs/model.md): Laguerre(a = 0.3, N = 10) or Haar blocked to 13
inputs on the x jerk, Haar 14 on the yaw jerk (Table 4), the y jerk pulse (a Laguerre
y jerk is infeasible).
"""

from dataclasses import dataclass

import numpy as np

from sim.errors import BasisError
from sim.planner.basis import from_matrix, haar, laguerre, pulse
from sim.planner.plan import Bases

FAMILIES = ("pulse", "haar", "laguerre")
AXES = ("x", "y", "yaw")


@dataclass(frozen=True)
class BasisChoice:
    """A basis family and its parameters, and the channels it goes on.

    Attributes:
        family: ``pulse``, ``haar``, ``laguerre`` or ``user``.
        axes: channels that get it; the others are pulse.
        laguerre_pole: a.
        laguerre_functions: N.
        haar_keep: coefficients kept per channel by Haar blocking.
        user_matrix: Φ for ``family="user"``.
    """

    family: str = "pulse"
    axes: tuple[str, ...] = ("x", "yaw")
    laguerre_pole: float = 0.3
    laguerre_functions: int = 10
    haar_keep: tuple[tuple[str, int], ...] = (("x", 13), ("y", 13), ("yaw", 14))
    user_matrix: np.ndarray | None = None

    @property
    def label(self) -> str:
        """Short name for file names and summaries."""
        return self.family

    def build(self, horizon: int) -> Bases:
        """The three bases over ``horizon`` samples."""
        unknown = set(self.axes) - set(AXES)
        if unknown:
            raise BasisError(f"unknown input channel(s) {sorted(unknown)}; choose from {AXES}")
        keep = dict(self.haar_keep)
        made = {}
        for axis in AXES:
            if axis not in self.axes or self.family == "pulse":
                made[axis] = pulse(horizon)
            elif self.family == "laguerre":
                made[axis] = laguerre(horizon, self.laguerre_pole, self.laguerre_functions)
            elif self.family == "haar":
                made[axis] = haar(horizon, min(keep.get(axis, horizon), horizon))
            elif self.family == "user":
                if self.user_matrix is None:
                    raise BasisError("a user basis needs its matrix Φ")
                check_user_matrix(self.user_matrix)
                made[axis] = from_matrix(self.user_matrix, "user")
                if made[axis].horizon != horizon:
                    raise BasisError(
                        f"the user basis has {made[axis].horizon} rows; the horizon has "
                        f"{horizon} samples"
                    )
            else:
                raise BasisError(f"unknown basis {self.family!r}; choose from {FAMILIES} or a file")
        return Bases(**made)


#: A user's basis column must have a Euclidean norm within these bounds: the QP's
#: coefficients scale as 1 / norm, and outside them its tolerances (absolute, about 1e-9)
#: and its Hessian (norm² times the weights) stop meaning anything. Scale the columns.
USER_COLUMN_NORM_RANGE = (1e-6, 1e6)
#: Largest condition number of a user's Φ with its columns scaled to unit norm: the QP's
#: Hessian holds Φᵀ W Φ, whose condition grows as its square (1e12 here, near where double
#: precision leaves a solver's 1e-9 tolerance no digits).
USER_MAX_CONDITION = 1e6


def load_user_matrix(path: str) -> np.ndarray:
    """Read Φ from a ``.npy`` file or a whitespace/comma separated text file, and check it.

    Raises:
        BasisError: unreadable, not a 2-D real numeric matrix, non-finite entries, a column
            norm outside :data:`USER_COLUMN_NORM_RANGE`, or columns (nearly) linearly
            dependent (condition above :data:`USER_MAX_CONDITION`).
    """
    try:
        if path.endswith(".npy"):
            matrix = np.load(path, allow_pickle=False)
        else:
            matrix = np.loadtxt(path, delimiter="," if path.endswith(".csv") else None, ndmin=2)
    except (OSError, ValueError) as err:
        raise BasisError(f"cannot read a basis matrix from {path!r}: {err}") from None
    check_user_matrix(matrix, path)
    return np.asarray(matrix, dtype=float)


def check_user_matrix(matrix: np.ndarray, source: str = "the user basis") -> None:
    """Refuse a Φ the pattern generator could not use reliably (see :func:`load_user_matrix`)."""
    matrix = np.asarray(matrix)
    kind = matrix.dtype.kind
    if kind not in "iuf":
        raise BasisError(f"{source}: Φ must hold real numbers, got {matrix.dtype} entries")
    if matrix.ndim != 2 or min(matrix.shape) < 1:
        raise BasisError(f"{source}: Φ must be a non-empty 2-D matrix, got shape {matrix.shape}")
    phi = matrix.astype(float)
    if not np.all(np.isfinite(phi)):
        raise BasisError(f"{source}: Φ has NaN or infinite entries")
    rows, cols = phi.shape
    if cols > rows:
        raise BasisError(f"{source}: Φ is {rows} x {cols}; it needs 1 <= n <= N_c columns")
    # the norms without overflow or underflow: each column scaled by its largest entry first
    peak = np.abs(phi).max(axis=0)
    norms = peak * np.linalg.norm(phi / np.where(peak > 0, peak, 1.0), axis=0)
    low, high = USER_COLUMN_NORM_RANGE
    off = np.flatnonzero((norms < low) | (norms > high))
    if off.size:
        j = int(off[0])
        raise BasisError(
            f"{source}: column {j} of Φ has norm {norms[j]:.3g}, outside [{low:g}, {high:g}]; "
            "scale the columns (e.g. to unit norm)"
        )
    singular = np.linalg.svd(phi / peak / (norms / peak), compute_uv=False)
    if singular[-1] <= 1e-9 * singular[0]:
        rank = int(np.sum(singular > 1e-9 * singular[0]))
        raise BasisError(
            f"{source}: Φ ({rows} x {cols}) has rank {rank}; its columns must be linearly "
            "independent"
        )
    condition = singular[0] / singular[-1]
    if condition > USER_MAX_CONDITION:
        raise BasisError(
            f"{source}: Φ's columns are nearly dependent (condition number {condition:.3g} "
            f"> {USER_MAX_CONDITION:g} with unit columns, numerically short of full rank); "
            "orthonormalise them (e.g. a QR decomposition)"
        )
