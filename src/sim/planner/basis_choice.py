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
                made[axis] = from_matrix(self.user_matrix, "user")
                if made[axis].horizon != horizon:
                    raise BasisError(
                        f"the user basis has {made[axis].horizon} rows; the horizon has "
                        f"{horizon} samples"
                    )
            else:
                raise BasisError(f"unknown basis {self.family!r}; choose from {FAMILIES} or a file")
        return Bases(**made)


def load_user_matrix(path: str) -> np.ndarray:
    """Read Φ from a ``.npy`` file or a whitespace/comma separated text file."""
    try:
        if path.endswith(".npy"):
            return np.load(path, allow_pickle=False)
        return np.loadtxt(path, delimiter="," if path.endswith(".csv") else None, ndmin=2)
    except (OSError, ValueError) as err:
        raise BasisError(f"cannot read a basis matrix from {path!r}: {err}") from None
