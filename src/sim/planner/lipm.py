"""Linear inverted pendulum with CoM-jerk input: one-step model and condensed prediction.

Per horizontal axis the state is x̂ = (c, ċ, c̈) of the CoM and the input is the jerk,
held constant over each sampling period T (eq. 1 of the paper, docs/model.md). Over a
horizon of N_p samples the positions, velocities, accelerations and CoPs are affine in
the jerk sequence U (eq. 2-4), so each is written ``X = S x̂ + P U`` with S (N_p x 3)
and P (N_p x N_p) computed once.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sim.maths import GRAVITY_M_S2


def step_matrices(period_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (1): x̂_{k+1} = A x̂_k + B u_k for one axis.

    Args:
        period_s: sampling period T [s].

    Returns:
        A (3 x 3) and B (3,).
    """
    t = period_s
    a = np.array([[1.0, t, t * t / 2.0], [0.0, 1.0, t], [0.0, 0.0, 1.0]])
    b = np.array([t**3 / 6.0, t * t / 2.0, t])
    return a, b


@dataclass(frozen=True)
class Lipm:
    """Condensed LIPM prediction over a horizon (eq. 2-4), one axis.

    Attributes:
        com_height_m: CoM height h above the ground [m].
        period_s: sampling period T [s].
        horizon: number of predicted samples N_p.
    """

    com_height_m: float = 0.877
    period_s: float = 0.1
    horizon: int = 16

    @cached_property
    def _step(self) -> tuple[np.ndarray, np.ndarray]:
        return step_matrices(self.period_s)

    @property
    def a(self) -> np.ndarray:
        """One-step state matrix A of eq. (1)."""
        return self._step[0]

    @property
    def b(self) -> np.ndarray:
        """One-step input vector B of eq. (1)."""
        return self._step[1]

    @property
    def omega(self) -> float:
        """Natural frequency ω = sqrt(g / h) [1/s]."""
        return float(np.sqrt(GRAVITY_M_S2 / self.com_height_m))

    @cached_property
    def cop_row(self) -> np.ndarray:
        """Eq. (3): CoP = C x̂ with C = [1, 0, -h/g]."""
        return np.array([1.0, 0.0, -self.com_height_m / GRAVITY_M_S2])

    @cached_property
    def state_maps(self) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (2): stacked states x̂_{k+1..k+N_p} = S x̂_k + P U.

        Returns:
            S of shape (N_p, 3, 3) and P of shape (N_p, 3, N_p): sample i's state is
            ``S[i] @ x0 + P[i] @ U``.
        """
        n = self.horizon
        s = np.zeros((n, 3, 3))
        p = np.zeros((n, 3, n))
        power = np.eye(3)
        for i in range(n):
            power = self.a @ power
            s[i] = power
            # x̂_{i+1} = A x̂_i + B u_i: the input j contributes A^(i-j) B.
            p[i, :, i] = self.b
            if i > 0:
                p[i, :, :i] = self.a @ p[i - 1, :, :i]
        return s, p

    def _rows(self, row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s, p = self.state_maps
        return np.einsum("j,ijk->ik", row, s), np.einsum("j,ijk->ik", row, p)

    @cached_property
    def position(self) -> tuple[np.ndarray, np.ndarray]:
        """(S_p, P_p): CoM positions over the horizon."""
        return self._rows(np.array([1.0, 0.0, 0.0]))

    @cached_property
    def velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """(S_v, P_v): CoM velocities over the horizon."""
        return self._rows(np.array([0.0, 1.0, 0.0]))

    @cached_property
    def acceleration(self) -> tuple[np.ndarray, np.ndarray]:
        """(S_a, P_a): CoM accelerations over the horizon."""
        return self._rows(np.array([0.0, 0.0, 1.0]))

    @cached_property
    def cop(self) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (4): (S_z, P_z) with CoPs over the horizon Z = S_z x̂ + P_z U."""
        return self._rows(self.cop_row)

    def advance(
        self, state: np.ndarray, jerk: float, duration_s: float | None = None
    ) -> np.ndarray:
        """Integrate one axis exactly under a constant jerk.

        Args:
            state: (c, ċ, c̈) [m, m/s, m/s²], or an array (..., 3) of such states.
            jerk: CoM jerk [m/s³] held over the interval.
            duration_s: interval length [s]; one period T by default.

        Returns:
            The state at the end of the interval.
        """
        a, b = step_matrices(self.period_s if duration_s is None else duration_s)
        return state @ a.T + jerk * b


def state_at(state: np.ndarray, jerk, tau_s: float, out: np.ndarray) -> np.ndarray:
    """The state reached from ``state`` after ``tau_s`` under a constant jerk, into ``out``.

    The same cubic as :func:`integrate`, for one time and without allocating (it runs at
    1 kHz), in Horner form; the two forms differ in the last bits of a float.

    Args:
        state: (3, ...) position, velocity, acceleration (one column per axis).
        jerk: (...) jerk per axis [m/s³].
        tau_s: time after the start of the interval [s].
        out: (3, ...) buffer for the state.

    Returns:
        ``out``.
    """
    c, v, a = state
    out[0] = c + tau_s * (v + tau_s * (a / 2.0 + tau_s * jerk / 6.0))
    out[1] = v + tau_s * (a + tau_s * jerk / 2.0)
    out[2] = a + tau_s * jerk
    return out


def axis_state_at(
    c: float, v: float, a: float, jerk: float, tau_s: float
) -> tuple[float, float, float]:
    """:func:`state_at` of one axis in Python floats: the same operations, the same bits.

    For the 1 kHz reference, where a handful of floats costs less than NumPy's calls.
    """
    return (
        c + tau_s * (v + tau_s * (a / 2.0 + tau_s * jerk / 6.0)),
        v + tau_s * (a + tau_s * jerk / 2.0),
        a + tau_s * jerk,
    )


def integrate(state: np.ndarray, jerk: np.ndarray, times_s: np.ndarray) -> np.ndarray:
    """States reached from ``state`` under a constant jerk, at each of ``times_s``.

    Args:
        state: (3, ...) position, velocity, acceleration (one column per axis).
        jerk: (...) jerk per axis [m/s³].
        times_s: (n,) times after the start of the interval [s].

    Returns:
        (n, 3, ...) states.
    """
    t = np.asarray(times_s, dtype=float).reshape((-1,) + (1,) * (np.ndim(state) - 1))
    c, v, a = state[0], state[1], state[2]
    return np.stack(
        [
            c + v * t + a * t**2 / 2.0 + jerk * t**3 / 6.0,
            v + a * t + jerk * t**2 / 2.0,
            a + jerk * t,
        ],
        axis=1,
    )
