"""What the pattern generator works with and produces: the bases, a plan and its cost."""

from dataclasses import dataclass

import numpy as np

from sim.planner.basis import Basis
from sim.planner.orientation import YawPlan


@dataclass(frozen=True)
class Bases:
    """One basis per input channel: x jerk, y jerk, yaw jerk."""

    x: Basis
    y: Basis
    yaw: Basis


@dataclass
class SolveStats:
    """Cost and outcome of one MPC cycle (both QPs).

    Not frozen, nor is :class:`Plan`: one of each is made every cycle, and a frozen
    dataclass's init costs about three times a plain one's (a tenth of the cycle's Python).

    Attributes:
        cycle_ms: build + solve of both QPs [ms].
        solver_ms: proxsuite calls alone, both QPs [ms].
        iterations: proxsuite iterations, position QP.
        yaw_iterations: proxsuite iterations, yaw QP (0: its unconstrained optimum held).
        n_variables: size of the position QP.
        n_constraints: inequality rows of the position QP.
        status: proxsuite's status of the position QP.
        feasible: both QPs solved; otherwise the previous plan, shifted, was kept.
    """

    cycle_ms: float
    solver_ms: float
    iterations: int
    yaw_iterations: int
    n_variables: int
    n_constraints: int
    status: str
    feasible: bool


@dataclass
class Plan:
    """One solve's plan over the horizon (world frame, SI units).

    Attributes:
        k: sample index of the solve (t = k T).
        com_jerk: (N_p, 2) CoM jerk [m/s³]; row 0 is applied over [t, t + T).
        com: (N_p, 3, 2) CoM (position, velocity, acceleration) x/y at t + (i + 1) T.
        zmp: (N_p, 2) CoP/ZMP of the LIPM at the samples [m].
        yaw: the waist-yaw plan.
        footholds: (n_footholds, 3) x, y, yaw of every foothold of the run, planned or landed.
        stats: cost and outcome.
        start_com: (3, 2) the CoM state the plan starts from, at t = k T.
        start_yaw: (3,) the waist-yaw state (θ, θ̇, θ̈) the plan starts from.
    """

    k: int
    com_jerk: np.ndarray
    com: np.ndarray
    zmp: np.ndarray
    yaw: YawPlan
    footholds: np.ndarray
    stats: SolveStats
    start_com: np.ndarray
    start_yaw: np.ndarray
